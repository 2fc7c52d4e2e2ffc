vmfer_add_test(host_cli_test SOURCES cli_test.cpp
  LIBRARIES tomlplusplus::tomlplusplus
  NEEDS_HOST NEEDS_PLUGINS vmfer_test_plugins uniform pendulum random td3 vmf)
vmfer_add_test(host_unit_test SOURCES host_unit_test.cpp LIBRARIES vmfer_host)
vmfer_add_test(checkpoint_test SOURCES checkpoint_test.cpp
  LIBRARIES vmfer_host
  NEEDS_HOST NEEDS_PLUGINS uniform pendulum td3 sac vmf per mujoco-envs)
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
# `vmfer render`: the animation read back with libwebp's decoder
# (libwebpdemux); render_stride from the host library.
find_package(PkgConfig REQUIRED)
pkg_check_modules(WEBPDEMUX REQUIRED IMPORTED_TARGET libwebpdemux)
vmfer_add_test(render_test SOURCES render_test.cpp
  LIBRARIES vmfer_host PkgConfig::WEBPDEMUX ${CMAKE_DL_LIBS}
  NEEDS_HOST NEEDS_PLUGINS mujoco-envs pendulum td3 uniform)
