# The tree as a subproject of another (outer/: add_subdirectory of this
# tree), built and run. It builds the host and two plugins only; label
# "package" with the other tests of how the tree is consumed.
add_test(NAME embed_as_subproject
         COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/embed_test.sh"
                 "${CMAKE_CURRENT_SOURCE_DIR}/outer" "${CMAKE_CURRENT_BINARY_DIR}/outer"
                 "${PROJECT_SOURCE_DIR}" "${CMAKE_CXX_COMPILER}" "${CMAKE_C_COMPILER}")
set_tests_properties(embed_as_subproject PROPERTIES LABELS package)
