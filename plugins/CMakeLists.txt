# One folder per plugin library, grouped by kind. A plugin may depend on abi/
# and sdk/ (and third-party libraries), never on the host or another plugin.
# A new plugin folder is added here.
foreach(child algorithms/random algorithms/redq algorithms/sac algorithms/td3
              envs/mujoco envs/pendulum envs/shooting
              samplers/per samplers/uniform samplers/vmf)
  add_subdirectory(${child})
endforeach()
