vmfer_add_test(host_cli_test SOURCES cli_test.cpp
  LIBRARIES tomlplusplus::tomlplusplus
  NEEDS_HOST NEEDS_PLUGINS vmfer_test_plugins uniform pendulum random td3 vmf)
vmfer_add_test(host_unit_test SOURCES host_unit_test.cpp LIBRARIES vmfer_host)
vmfer_add_test(checkpoint_test SOURCES checkpoint_test.cpp
  LIBRARIES vmfer_host
  NEEDS_HOST NEEDS_PLUGINS uniform pendulum td3 sac vmf per mujoco-envs)
