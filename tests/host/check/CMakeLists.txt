# `vmfer check` on every built-in plugin library: the ABI contract suite
# (tests run in a child process per library; see host/check/check.cpp).
get_property(builtin GLOBAL PROPERTY VMFER_BUILTIN_PLUGINS)
foreach(plugin ${builtin})
  add_test(NAME "conformance: ${plugin}"
           COMMAND vmfer check "$<TARGET_FILE:${plugin}>")
endforeach()
