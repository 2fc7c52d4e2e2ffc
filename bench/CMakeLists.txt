# Benchmarks: programs that print their figures (Google Benchmark or plain).
# They are built, never run by ctest: speed is measured, not unit-tested.
find_package(benchmark REQUIRED)
foreach(child e2e envs learner samplers)
  add_subdirectory(${child})
endforeach()
