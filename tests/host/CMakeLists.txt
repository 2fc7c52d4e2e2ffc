vmfer_add_test(host_cli_test SOURCES cli_test.cpp
  LIBRARIES tomlplusplus::tomlplusplus
  NEEDS_HOST NEEDS_PLUGINS vmfer_test_plugins uniform pendulum random td3 vmf)
vmfer_add_test(host_unit_test SOURCES host_unit_test.cpp LIBRARIES vmfer_host)
vmfer_add_test(checkpoint_test SOURCES checkpoint_test.cpp
  LIBRARIES vmfer_host
  NEEDS_HOST NEEDS_PLUGINS uniform pendulum td3 sac vmf per mujoco-envs)
# `vmfer render`: the animation read back with libwebp's decoder
# (libwebpdemux); render_stride from the host library.
find_package(PkgConfig REQUIRED)
pkg_check_modules(WEBPDEMUX REQUIRED IMPORTED_TARGET libwebpdemux)
vmfer_add_test(render_test SOURCES render_test.cpp
  LIBRARIES vmfer_host PkgConfig::WEBPDEMUX ${CMAKE_DL_LIBS}
  NEEDS_HOST NEEDS_PLUGINS mujoco-envs pendulum td3 uniform)
