# vmfer train: checkpoints and resume (runs MuJoCo tasks).
if(TARGET mujoco-envs)
  vmfer_add_test(checkpoint_test SOURCES checkpoint_test.cpp
    LIBRARIES vmfer_host
    NEEDS_HOST NEEDS_PLUGINS uniform pendulum td3 sac vmf per mujoco-envs
    vmfer_test_plugins)
endif()
