add_executable(learner_bench learner_bench.cpp)
target_link_libraries(learner_bench PRIVATE vmfer::nn)
add_executable(thin_bench thin_bench.cpp)
target_link_libraries(thin_bench PRIVATE vmfer::nn)
