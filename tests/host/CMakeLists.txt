# Tests of the host, one folder per part of host/ (core, train, check,
# report, sweep, render); cli_test.cpp runs the program's command line.
vmfer_add_test(host_cli_test SOURCES cli_test.cpp
  LIBRARIES tomlplusplus::tomlplusplus
  NEEDS_HOST NEEDS_PLUGINS vmfer_test_plugins uniform pendulum random td3 vmf)

add_subdirectory(core)
add_subdirectory(train)
add_subdirectory(check)
add_subdirectory(report)
add_subdirectory(sweep)
add_subdirectory(render)
