vmfer_add_test(host_cli_test SOURCES cli_test.cpp
  LIBRARIES tomlplusplus::tomlplusplus
  NEEDS_HOST NEEDS_PLUGINS vmfer_test_plugins uniform pendulum random td3 vmf)
vmfer_add_test(host_unit_test SOURCES host_unit_test.cpp LIBRARIES vmfer_host)
# Checkpoint and render tests run MuJoCo tasks.
if(TARGET mujoco-envs)
  vmfer_add_test(checkpoint_test SOURCES checkpoint_test.cpp
    LIBRARIES vmfer_host
    NEEDS_HOST NEEDS_PLUGINS uniform pendulum td3 sac vmf per mujoco-envs
    vmfer_test_plugins)
endif()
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
if(TARGET mujoco-envs)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(WEBPDEMUX REQUIRED IMPORTED_TARGET libwebpdemux)
  vmfer_add_test(render_test SOURCES render_test.cpp
    LIBRARIES vmfer_host PkgConfig::WEBPDEMUX ${CMAKE_DL_LIBS}
    NEEDS_HOST NEEDS_PLUGINS mujoco-envs pendulum td3 uniform)
endif()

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
