# Test plugin libraries, written to <build>/tests/test-plugins (not the
# built-in plugin folder). broken.c builds one deliberately broken library per
# flaw; probe.cpp is a valid SDK plugin that checks the training loop.
set(out "${PROJECT_BINARY_DIR}/tests/test-plugins")
set(test_plugins)
foreach(flaw NO_ENTRY MAJOR MINOR NULL_FACTORY_FN INIT BAD_ID CREATE NULL_STEP NAN_OBS CRASH
             CRASH_INIT CRASH_FACTORY CRASH_AFTER_OTHERS HANG_INIT HANG_STEP SHARED_STATE
             BAD_OFFERS BAD_VERSION)
  string(TOLOWER "${flaw}" lower)
  string(REPLACE "_" "-" name "broken-${lower}")
  add_library(${name} MODULE broken.c)
  target_link_libraries(${name} PRIVATE vmfer::abi)
  target_compile_definitions(${name} PRIVATE BROKEN_${flaw} ENV_ID="${name}")
  # The crashes must be real signals, not UBSan's reports of the null store.
  if(VMFER_SANITIZE)
    target_compile_options(${name} PRIVATE -fno-sanitize=undefined)
  endif()
  # Each flaw leaves parts of the valid plugin unused.
  target_compile_options(${name} PRIVATE -Wno-unused-function -Wno-unused-const-variable)
  # A library that hangs gets a folder of its own, so that only the tests
  # that want it wait for the loader's time-out.
  set(dir "${out}")
  if(flaw STREQUAL "HANG_INIT")
    set(dir "${out}/hanging")
  endif()
  set_target_properties(${name} PROPERTIES PREFIX "" C_VISIBILITY_PRESET hidden
    LIBRARY_OUTPUT_DIRECTORY "${dir}")
  list(APPEND test_plugins ${name})
endforeach()
# A valid library whose id duplicates the built-in "pendulum".
add_library(duplicate-pendulum MODULE broken.c)
target_link_libraries(duplicate-pendulum PRIVATE vmfer::abi)
target_compile_definitions(duplicate-pendulum PRIVATE ENV_ID="pendulum")
set_target_properties(duplicate-pendulum PROPERTIES PREFIX "" C_VISIBILITY_PRESET hidden
  LIBRARY_OUTPUT_DIRECTORY "${out}")
list(APPEND test_plugins duplicate-pendulum)

vmfer_add_plugin(probe SOURCES probe.cpp OUTPUT_DIR "${out}" NO_INSTALL)
list(APPEND test_plugins probe)
# fragile.cpp: a valid SDK algorithm, and one library per flaw that only the
# deeper checks of `vmfer check` reach (a leak, a crash on NaN), and one
# that is slow to destroy (for the host's signal handling as it leaves).
foreach(flaw NONE LEAK CRASH_NAN SLOW_EXIT)
  set(name fragile)
  if(NOT flaw STREQUAL "NONE")
    string(TOLOWER "${flaw}" lower)
    string(REPLACE "_" "-" lower "${lower}")
    set(name "fragile-${lower}")
  endif()
  vmfer_add_plugin(${name} SOURCES fragile.cpp OUTPUT_DIR "${out}" NO_INSTALL)
  target_compile_definitions(${name} PRIVATE FRAGILE_${flaw} ALG_ID="${name}")
  # The crash must be a real signal, not UBSan's report of the null store.
  if(VMFER_SANITIZE)
    target_compile_options(${name} PRIVATE -fno-sanitize=undefined)
  endif()
  list(APPEND test_plugins ${name})
endforeach()
# kinked.cpp: a valid SDK algorithm whose critics have two kinks close around
# the actor's action, and one library per flaw that the gradient check finds
# (wrong gradients, kinks at too many samples).
foreach(flaw NONE SWAPPED EVERYWHERE)
  set(name kinked)
  if(NOT flaw STREQUAL "NONE")
    string(TOLOWER "${flaw}" lower)
    set(name "kinked-${lower}")
  endif()
  vmfer_add_plugin(${name} SOURCES kinked.cpp OUTPUT_DIR "${out}" NO_INSTALL)
  target_compile_definitions(${name} PRIVATE KINKED_${flaw} ALG_ID="${name}")
  list(APPEND test_plugins ${name})
endforeach()
# careless.cpp: a valid prioritised sampler, and one library per mistake of
# a new sampler author that `vmfer check` must fail (a reserved field not
# zero, feedback declared in one place only, stale feedback applied,
# importance weights above 1 after feedback).
foreach(flaw NONE RESERVED NEEDS_ONLY UNLISTED STALE HEAVY)
  set(name careless)
  if(NOT flaw STREQUAL "NONE")
    string(TOLOWER "${flaw}" lower)
    string(REPLACE "_" "-" lower "${lower}")
    set(name "careless-${lower}")
  endif()
  vmfer_add_plugin(${name} SOURCES careless.cpp OUTPUT_DIR "${out}" NO_INSTALL)
  target_compile_definitions(${name} PRIVATE CARELESS_${flaw} SAMPLER_ID="${name}")
  list(APPEND test_plugins ${name})
endforeach()
# quitter.cpp: an environment that ends the process with status 0 in the
# middle of a run (exit(0) or _exit(0)), which `vmfer sweep` must count as
# a failed run.
vmfer_add_plugin(quitter SOURCES quitter.cpp OUTPUT_DIR "${out}" NO_INSTALL)
list(APPEND test_plugins quitter)
add_custom_target(vmfer_test_plugins DEPENDS ${test_plugins})
