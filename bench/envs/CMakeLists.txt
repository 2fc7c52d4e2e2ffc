# Environment step cost through the ABI against raw MuJoCo (a plain program
# that prints its figures; see docs/tasks.md).
if(VMFER_WITH_MUJOCO)
  find_package(mujoco REQUIRED)
  add_executable(bench_env_step bench_env_step.cpp)
  target_include_directories(bench_env_step PRIVATE
    "${PROJECT_SOURCE_DIR}/tests/envs")
  target_link_libraries(bench_env_step PRIVATE vmfer::abi mujoco::mujoco
                        ${CMAKE_DL_LIBS})
  target_compile_definitions(bench_env_step PRIVATE
    VMFER_PLUGIN_DIR="${VMFER_PLUGIN_OUTPUT_DIR}")
  add_dependencies(bench_env_step mujoco-envs)
  set_target_properties(bench_env_step PROPERTIES
    RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/bench")
endif()
