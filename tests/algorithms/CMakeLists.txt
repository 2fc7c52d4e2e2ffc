vmfer_add_test(algorithms_test SOURCES algorithms_test.cpp alloc_counter.cpp
  LIBRARIES vmfer::nn)
vmfer_add_test(algorithms_learning_test SOURCES learning_test.cpp
  LABELS learning NEEDS_HOST NEEDS_PLUGINS td3 sac pendulum uniform)
vmfer_add_test(algorithms_host_test SOURCES host_test.cpp
  NEEDS_HOST NEEDS_PLUGINS td3 sac redq pendulum uniform)
