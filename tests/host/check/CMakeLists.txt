# `vmfer check` on every built-in plugin library: the ABI contract suite
# (tests run in a child process per library; see host/check/check.cpp).
get_property(builtin GLOBAL PROPERTY VMFER_BUILTIN_PLUGINS)
foreach(plugin ${builtin})
  add_test(NAME "conformance: ${plugin}"
           COMMAND vmfer check "$<TARGET_FILE:${plugin}>")
endforeach()

# `vmfer check` on the deliberately careless samplers of
# tests/test-plugins/careless.cpp: each mistake fails its named check.
vmfer_add_test(host_check_test SOURCES check_test.cpp
  NEEDS_HOST NEEDS_PLUGINS vmfer_test_plugins uniform pendulum random td3)
