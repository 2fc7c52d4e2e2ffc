# Tests of the host, one folder per part of host/ (core, train, check,
# report, sweep, render); cli_test.cpp runs the program's command line.
vmfer_add_test(host_cli_test SOURCES cli_test.cpp
  LIBRARIES tomlplusplus::tomlplusplus
  NEEDS_HOST NEEDS_PLUGINS vmfer_test_plugins uniform pendulum random td3 vmf)

# The parts include one way: the build's views of host/ hold the rule.
add_test(NAME host_parts_include_one_way
         COMMAND "${CMAKE_COMMAND}" -DCXX=${CMAKE_CXX_COMPILER}
                 -DVIEW=${PROJECT_BINARY_DIR}/host/view/train
                 -DOUT=${CMAKE_CURRENT_BINARY_DIR}
                 -P "${CMAKE_CURRENT_SOURCE_DIR}/parts/include_rule.cmake")

add_subdirectory(core)
add_subdirectory(train)
add_subdirectory(check)
add_subdirectory(report)
add_subdirectory(sweep)
add_subdirectory(render)
