# Fuzz targets (libFuzzer) for every reader of outside input: the TOML
# configuration with its validation, --set overrides, plugin descriptors and
# schemas, checkpoints, the sweep file, report's CSV files.
#
# In every build each target is also an ordinary program (fuzz_main.cpp) that
# ctest runs over the seed corpus and the regressions (crashes found, kept):
# label "fuzz-regression". With -DVMFER_FUZZ=ON and clang, the targets link
# libFuzzer instead and ctest fuzzes each for VMFER_FUZZ_SECONDS (label
# "fuzz"); scripts/test.sh does that pass.
set(VMFER_FUZZ_SECONDS 5 CACHE STRING "seconds of fuzzing per target in ctest")
# The fuzzing build does not build plugins (modules with the fuzzer's
# instrumentation cannot be linked on their own); the configuration targets
# resolve against the plugin folder of another build, when given.
set(VMFER_FUZZ_PLUGIN_DIR "" CACHE PATH "built-in plugin folder for the fuzzing build")
set(targets config set descriptor checkpoint sweep_file report_csv)
add_custom_target(vmfer_fuzzers)
foreach(t ${targets})
  set(exe fuzz_${t})
  if(VMFER_FUZZ)
    add_executable(${exe} fuzz_${t}.cpp)
    target_link_options(${exe} PRIVATE -fsanitize=fuzzer)
  else()
    add_executable(${exe} fuzz_${t}.cpp fuzz_main.cpp)
  endif()
  target_link_libraries(${exe} PRIVATE vmfer_host_core)
  # The sweep file parser and report's CSV reader live in their parts.
  if(t STREQUAL "sweep_file")
    target_link_libraries(${exe} PRIVATE vmfer_host_sweep)
  elseif(t STREQUAL "report_csv")
    target_link_libraries(${exe} PRIVATE vmfer_host_report)
  endif()
  target_include_directories(${exe} PRIVATE "${PROJECT_SOURCE_DIR}/host")
  set_target_properties(${exe} PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/tests")
  add_dependencies(vmfer_fuzzers ${exe})
  set(corpus "${CMAKE_CURRENT_SOURCE_DIR}/corpus/${t}")
  set(regressions "${CMAKE_CURRENT_SOURCE_DIR}/regressions/${t}")
  set(dirs "${corpus}")
  if(EXISTS "${regressions}")
    list(APPEND dirs "${regressions}")
  endif()
  if(VMFER_FUZZ)
    set(work "${CMAKE_CURRENT_BINARY_DIR}/corpus-${t}")
    file(MAKE_DIRECTORY "${work}")
    add_test(NAME "fuzz: ${t}"
      COMMAND ${exe} -max_total_time=${VMFER_FUZZ_SECONDS} -timeout=10
              -rss_limit_mb=2048 -print_final_stats=1 "${work}" ${dirs})
    set_tests_properties("fuzz: ${t}" PROPERTIES LABELS fuzz
      ENVIRONMENT "VMFER_FUZZ_PLUGINS=${VMFER_FUZZ_PLUGIN_DIR}")
  else()
    add_test(NAME "fuzz regressions: ${t}" COMMAND ${exe} ${dirs})
    set_tests_properties("fuzz regressions: ${t}" PROPERTIES
      LABELS fuzz-regression
      ENVIRONMENT "VMFER_FUZZ_PLUGINS=${VMFER_PLUGIN_OUTPUT_DIR}")
  endif()
endforeach()
# Outside fuzzing, the configuration targets resolve against this build's
# built-in plugins.
if(NOT VMFER_FUZZ)
  add_dependencies(vmfer_fuzzers uniform pendulum td3 vmf per)
endif()
