# bench_samplers: sample(256) + update(256) of every sampler plugin at
# N = 1e5, 1e6, 2e6 (docs/performance.md, "## Samplers"). Built, not run by
# ctest. Run: <build>/bin/bench_samplers [iterations] [N ...]
add_executable(bench_samplers bench_samplers.cpp)
target_include_directories(bench_samplers PRIVATE
  "${CMAKE_SOURCE_DIR}/tests/samplers")
target_link_libraries(bench_samplers PRIVATE vmfer::sdk ${CMAKE_DL_LIBS})
target_compile_definitions(bench_samplers PRIVATE
  VMFER_PLUGIN_DIR="${VMFER_PLUGIN_OUTPUT_DIR}")
add_dependencies(bench_samplers per vmf uniform)

# bench_in_situ: the actor samplers beside a td3 learner and an N-row
# replay, in turns (docs/performance.md, "## Samplers"). Built, not run by
# ctest. Run: <build>/bin/bench_in_situ [N] [ROUNDS] [UPDATES] [SAMPLER ...]
include(${CMAKE_SOURCE_DIR}/sdk/vmfer/sdk/nn/nn.cmake)
add_executable(bench_in_situ bench_in_situ.cpp)
target_include_directories(bench_in_situ PRIVATE
  "${CMAKE_SOURCE_DIR}/tests/samplers")
target_link_libraries(bench_in_situ PRIVATE vmfer::nn ${CMAKE_DL_LIBS})
target_compile_definitions(bench_in_situ PRIVATE
  VMFER_PLUGIN_DIR="${VMFER_PLUGIN_OUTPUT_DIR}")
add_dependencies(bench_in_situ vmf uniform)
