# vmfer_add_plugin(NAME SOURCES ... [LIBRARIES ...] [OUTPUT_DIR dir] [NO_INSTALL]
#                  [ABI_ONLY])
#
# Builds a plugin library: a MODULE named vmfer-NAME.so with hidden
# visibility that exports only `vmfer_entry`, linked against the SDK
# (vmfer::sdk) and LIBRARIES, and installed (unless NO_INSTALL) into the
# plugin folder that the installed host searches, VMFER_PLUGIN_SUBDIR below
# the install prefix. ABI_ONLY links the C headers (vmfer::abi) instead of
# the C++ SDK: for a plugin written in C against <vmfer/vmfer.h> alone, in a
# project that need not enable C++ (examples/c-templates).
#
# The same function serves the vmfer tree and, through find_package(vmfer),
# projects of their own. In the tree (VMFER_PLUGIN_OUTPUT_DIR is set), a
# plugin without OUTPUT_DIR is written to the built-in plugin folder of the
# build tree and is a built-in plugin, which the conformance tests check.
# Elsewhere it is written to OUTPUT_DIR, or where CMake writes libraries
# (CMAKE_LIBRARY_OUTPUT_DIRECTORY, else the current binary folder).
#
# A project that names no build type (no CMAKE_BUILD_TYPE, one-configuration
# generators) gets its plugins compiled with the flags of Release
# (CMAKE_<LANG>_FLAGS_RELEASE, -O3 -DNDEBUG with GCC and Clang) instead of
# CMake's empty default, which optimises nothing; any build type named,
# Debug included, is left as it is.
function(vmfer_add_plugin name)
  cmake_parse_arguments(ARG "NO_INSTALL;ABI_ONLY" "OUTPUT_DIR" "SOURCES;LIBRARIES" ${ARGN})
  if(NOT ARG_OUTPUT_DIR AND VMFER_PLUGIN_OUTPUT_DIR)
    set(ARG_OUTPUT_DIR "${VMFER_PLUGIN_OUTPUT_DIR}")
    # Built-in plugins are listed for the conformance tests (tests/conformance).
    set_property(GLOBAL APPEND PROPERTY VMFER_BUILTIN_PLUGINS ${name})
  endif()
  add_library(${name} MODULE ${ARG_SOURCES})
  if(ARG_ABI_ONLY)
    target_link_libraries(${name} PRIVATE vmfer::abi ${ARG_LIBRARIES})
  else()
    target_link_libraries(${name} PRIVATE vmfer::sdk ${ARG_LIBRARIES})
  endif()
  set_target_properties(${name} PROPERTIES
    PREFIX ""
    OUTPUT_NAME "vmfer-${name}"
    C_VISIBILITY_PRESET hidden
    CXX_VISIBILITY_PRESET hidden
    VISIBILITY_INLINES_HIDDEN ON)
  if(ARG_OUTPUT_DIR)
    set_target_properties(${name} PROPERTIES LIBRARY_OUTPUT_DIRECTORY "${ARG_OUTPUT_DIR}")
  endif()
  # No build type named: the Release flags, per language (see above).
  foreach(lang C CXX)
    separate_arguments(release NATIVE_COMMAND "${CMAKE_${lang}_FLAGS_RELEASE}")
    target_compile_options(${name} PRIVATE
      "$<$<AND:$<CONFIG:>,$<COMPILE_LANGUAGE:${lang}>>:${release}>")
  endforeach()
  # Refuse undefined symbols at link time rather than at dlopen time. The
  # flag is the GNU linkers' (ld, gold, lld and mold: the linkers of ELF
  # platforms); other linkers get none.
  if(CMAKE_EXECUTABLE_FORMAT STREQUAL "ELF")
    target_link_options(${name} PRIVATE "LINKER:--no-undefined")
  endif()
  if(NOT ARG_NO_INSTALL)
    install(TARGETS ${name} LIBRARY DESTINATION ${VMFER_PLUGIN_SUBDIR})
  endif()
endfunction()
