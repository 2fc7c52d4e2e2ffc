# Documentation generated from or copied out of the code must match it.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME docs_match_code COMMAND Python3::Interpreter "${PROJECT_SOURCE_DIR}/scripts/check-docs.py")
