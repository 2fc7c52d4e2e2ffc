# `vmfer render`: the animation read back with libwebp's decoder
# (libwebpdemux); render_stride from the host library.
if(TARGET mujoco-envs)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(WEBPDEMUX REQUIRED IMPORTED_TARGET libwebpdemux)
  vmfer_add_test(render_test SOURCES render_test.cpp
    LIBRARIES vmfer_host PkgConfig::WEBPDEMUX ${CMAKE_DL_LIBS}
    NEEDS_HOST NEEDS_PLUGINS mujoco-envs pendulum td3 uniform)
endif()

