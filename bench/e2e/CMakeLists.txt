# End-to-end speed of the real host: bench-env (a near-free environment) is
# built outside the built-in plugin folder; e2e_updates.sh drives `vmfer train`.
vmfer_add_plugin(bench-env SOURCES bench_env.cpp
  OUTPUT_DIR "${PROJECT_BINARY_DIR}/bench/plugins" NO_INSTALL)
# bench-gradients: uniform draws with the vMF samplers' gradient feedback,
# the ceiling of such a sampler in e2e_updates.sh.
vmfer_add_plugin(bench-gradients SOURCES bench_gradients.cpp
  OUTPUT_DIR "${PROJECT_BINARY_DIR}/bench/plugins" NO_INSTALL)
