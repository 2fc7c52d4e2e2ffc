# vmfer sweep: tiny sweeps of pendulum runs through the vmfer executable.
set(sweep_plugins vmfer_test_plugins uniform pendulum random td3 vmf)
set(sweep_table1 OFF)
if(TARGET mujoco-envs AND TARGET sac AND TARGET per)
  # configs/paper/table1.sweep.toml is resolved too (a dry run).
  list(APPEND sweep_plugins mujoco-envs sac per)
  set(sweep_table1 ON)
endif()
vmfer_add_test(host_sweep_test SOURCES sweep_test.cpp
  LIBRARIES tomlplusplus::tomlplusplus
  NEEDS_HOST NEEDS_PLUGINS ${sweep_plugins})
if(sweep_table1)
  target_compile_definitions(host_sweep_test PRIVATE VMFER_TEST_TABLE1=1)
endif()
# The same sweep under mpirun (label "mpi": Open MPI's own allocations are
# reported as leaks by LeakSanitizer, so the sanitizer pass leaves it out).
if(VMFER_HAVE_MPI AND MPIEXEC_EXECUTABLE)
  vmfer_add_test(host_sweep_mpi_test SOURCES sweep_mpi_test.cpp
    LABELS mpi NEEDS_HOST NEEDS_PLUGINS uniform pendulum td3 vmf)
  target_compile_definitions(host_sweep_mpi_test PRIVATE
    VMFER_MPIEXEC="${MPIEXEC_EXECUTABLE}")
endif()
