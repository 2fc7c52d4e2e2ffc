# Sampler tests: the SDK replay structures directly, and the per, vmf and
# uniform plugins through their C tables (dlopen from VMFER_PLUGIN_DIR).
vmfer_add_test(test_replay_structures SOURCES test_replay_structures.cpp)
vmfer_add_test(test_sampler_plugins SOURCES test_sampler_plugins.cpp
  LIBRARIES ${CMAKE_DL_LIBS} NEEDS_PLUGINS per vmf uniform)
# per with the reference code's settings (new transitions at 1e-8, fixed
# beta); the states of 1.0 (saved_states.inc) saved and loaded unchanged.
vmfer_add_test(test_per_reference SOURCES test_per_reference.cpp
  LIBRARIES ${CMAKE_DL_LIBS} NEEDS_PLUGINS per)
vmfer_add_test(test_saved_states SOURCES test_saved_states.cpp
  LIBRARIES ${CMAKE_DL_LIBS} NEEDS_PLUGINS per vmf)

# The configs of configs/paper/ through the host: a 400-step run each (a few
# seconds in all). Needs the algorithms and the MuJoCo environments.
if(TARGET td3 AND TARGET sac AND TARGET mujoco-envs)
  vmfer_add_test(test_paper_configs SOURCES test_paper_configs.cpp NEEDS_HOST
    NEEDS_PLUGINS per vmf uniform td3 sac mujoco-envs)
endif()
