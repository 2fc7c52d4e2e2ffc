# Sampler benchmarks: built, not run by ctest (docs/performance.md,
# "## Samplers"). They load the sampler plugins of this build through their C
# tables with the test harness (tests/samplers/harness.hpp).
function(vmfer_sampler_bench name link)
  add_executable(${name} ${name}.cpp)
  target_include_directories(${name} PRIVATE
    "${PROJECT_SOURCE_DIR}/tests/samplers")
  target_link_libraries(${name} PRIVATE ${link} ${CMAKE_DL_LIBS})
  target_compile_definitions(${name} PRIVATE
    VMFER_PLUGIN_DIR="${VMFER_PLUGIN_OUTPUT_DIR}")
  add_dependencies(${name} ${ARGN})
endfunction()

# bench_samplers: sample(256) + update(256) of every sampler plugin at
# N = 1e5, 1e6, 2e6. Run: <build>/bin/bench_samplers [iterations] [N ...]
vmfer_sampler_bench(bench_samplers vmfer::sdk per vmf uniform)

# bench_in_situ: the actor samplers beside a td3 learner and an N-row
# replay, in turns. Run: <build>/bin/bench_in_situ [N] [ROUNDS] [UPDATES]
# [SAMPLER ...]
vmfer_sampler_bench(bench_in_situ vmfer::nn vmf uniform)

# compare_samplers: one sampler from two plugin libraries (before and after a
# change), the same calls, the same draws, weights, metrics and saved bytes.
# Run: <build>/bin/compare_samplers OLD.so NEW.so ID [CAPACITY] [ROUNDS]
vmfer_sampler_bench(compare_samplers vmfer::sdk per vmf uniform)
