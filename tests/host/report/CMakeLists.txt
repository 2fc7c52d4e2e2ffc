# report_test checks every SVG with python3's XML parser; the interpreter
# itself, not a launcher script (a pyenv shim costs a second per call).
find_package(Python3 REQUIRED COMPONENTS Interpreter)
execute_process(COMMAND "${Python3_EXECUTABLE}" -c "import sys; print(sys.executable)"
  OUTPUT_VARIABLE VMFER_PYTHON OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE rc)
if(NOT rc EQUAL 0 OR NOT EXISTS "${VMFER_PYTHON}")
  set(VMFER_PYTHON "${Python3_EXECUTABLE}")
endif()
vmfer_add_test(report_test SOURCES report_test.cpp LIBRARIES vmfer_host NEEDS_HOST)
target_compile_definitions(report_test PRIVATE VMFER_PYTHON="${VMFER_PYTHON}")
# The aggregate statistics (IQM, probability of improvement, performance
# profiles, stratified bootstrap) against hand-computed values.
vmfer_add_test(report_robust_test SOURCES robust_test.cpp LIBRARIES vmfer_host)
# Damaged run folders (steps out of order, non-finite evaluations, seeds
# apart) and an eval.csv far longer than a figure.
vmfer_add_test(report_faults_test SOURCES report_faults_test.cpp LIBRARIES vmfer_host NEEDS_HOST)
