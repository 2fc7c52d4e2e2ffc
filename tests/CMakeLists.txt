# Catch2 v2 tests, run by ctest. Labels: "learning" marks the slow tests that
# train an agent; the sanitizer pass of .ci/run leaves them out.
find_package(Catch2 REQUIRED)
include(Catch)

# vmfer_add_test(NAME SOURCES ... [LIBRARIES ...] [LABELS ...] [NEEDS_HOST]
#                [NEEDS_PLUGINS target ...])
# A Catch2 executable; every TEST_CASE becomes one ctest test with LABELS.
# Tests can run the host through the VMFER_EXE definition (NEEDS_HOST makes
# the test depend on it) and find the built-in plugins in VMFER_PLUGIN_DIR.
function(vmfer_add_test name)
  cmake_parse_arguments(ARG "NEEDS_HOST" "" "SOURCES;LIBRARIES;LABELS;NEEDS_PLUGINS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE Catch2::Catch2WithMain vmfer::sdk ${ARG_LIBRARIES})
  target_compile_definitions(${name} PRIVATE
    VMFER_EXE="$<TARGET_FILE:vmfer>"
    VMFER_PLUGIN_DIR="${VMFER_PLUGIN_OUTPUT_DIR}"
    VMFER_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    VMFER_TEST_PLUGIN_DIR="${PROJECT_BINARY_DIR}/tests/test-plugins")
  if(ARG_NEEDS_HOST)
    add_dependencies(${name} vmfer)
  endif()
  if(ARG_NEEDS_PLUGINS)
    add_dependencies(${name} ${ARG_NEEDS_PLUGINS})
  endif()
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/tests")
  # A test that cannot run on this machine fails with VMFER_SKIP's mark
  # (tests/support/skip.hpp), which ctest reports as skipped.
  set(props PROPERTIES SKIP_REGULAR_EXPRESSION "vmfer-test-skipped:")
  if(ARG_LABELS)
    list(APPEND props LABELS "${ARG_LABELS}")
  endif()
  catch_discover_tests(${name} TEST_PREFIX "${name}: " ${props})
endfunction()

# A fuzzing build (VMFER_FUZZ) builds the fuzz targets only.
if(VMFER_FUZZ)
  add_subdirectory(fuzz)
  return()
endif()

# One folder per part of the tree; a new folder of tests is added here.
# (support/ and sanitize/ hold no tests of their own: the test support
# headers and the sanitizers' suppression files.)
foreach(child abi algorithms docs embed envs fuzz host install learning nn python
              samplers sdk test-plugins)
  add_subdirectory(${child})
endforeach()
