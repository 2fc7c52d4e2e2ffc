# The Python package's tests (pytest, tests/python/test_*.py): one ctest
# test, label "python", run with the interpreter the package was built for
# and PYTHONPATH at the build tree's python/ folder. sampler_draws drives
# the sampler plugins from C++ for the tests that compare draws.
if(NOT TARGET _vmfer)
  message(STATUS "Python tests skipped: the Python package is not built")
  return()
endif()

add_executable(sampler_draws sampler_draws.cpp)
target_include_directories(sampler_draws PRIVATE
  "${PROJECT_SOURCE_DIR}/tests/samplers")
target_link_libraries(sampler_draws PRIVATE vmfer::sdk ${CMAKE_DL_LIBS})
target_compile_definitions(sampler_draws PRIVATE
  VMFER_PLUGIN_DIR="${VMFER_PLUGIN_OUTPUT_DIR}")
set_target_properties(sampler_draws PROPERTIES
  RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/tests")
# The tests load these (and the test plugins) from the build tree.
add_dependencies(sampler_draws uniform per vmf probe duplicate-pendulum)

# -p no:cacheprovider: nothing is written into the source tree.
add_test(NAME python
         COMMAND "${Python_EXECUTABLE}" -m pytest "${CMAKE_CURRENT_SOURCE_DIR}"
                 -q -p no:cacheprovider
         WORKING_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}")
set_tests_properties(python PROPERTIES
  LABELS python
  ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;VMFER_SAMPLER_DRAWS=$<TARGET_FILE:sampler_draws>;VMFER_EXE=$<TARGET_FILE:vmfer>;VMFER_TEST_PLUGIN_DIR=${PROJECT_BINARY_DIR}/tests/test-plugins;PYTHONDONTWRITEBYTECODE=1")
