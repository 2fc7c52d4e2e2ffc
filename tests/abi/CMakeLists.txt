# Strict builds of the ABI headers: a warning or a layout change fails the
# build, so the test cannot pass with a broken contract.
add_library(vmfer_abi_strict_c OBJECT layout.c headers_c11.c)
target_link_libraries(vmfer_abi_strict_c PRIVATE vmfer::abi)
set_target_properties(vmfer_abi_strict_c PROPERTIES C_STANDARD 11 C_EXTENSIONS OFF)
target_compile_options(vmfer_abi_strict_c PRIVATE -Wall -Wextra -pedantic -Werror)

add_library(vmfer_abi_strict_cxx OBJECT headers_cxx17.cpp)
target_link_libraries(vmfer_abi_strict_cxx PRIVATE vmfer::abi)
set_target_properties(vmfer_abi_strict_cxx PROPERTIES CXX_STANDARD 17 CXX_EXTENSIONS OFF)
target_compile_options(vmfer_abi_strict_cxx PRIVATE -Wall -Wextra -pedantic -Werror)

vmfer_add_test(abi_test SOURCES abi_test.cpp
  $<TARGET_OBJECTS:vmfer_abi_strict_c> $<TARGET_OBJECTS:vmfer_abi_strict_cxx>)

# The frozen contract of each published release (tests/abi/frozen-<version>/:
# the headers as released): no published struct, table, constant or header
# may change (frozen_check.py), and a plugin built against the frozen
# headers alone loads and runs in the current host.
find_package(Python3 COMPONENTS Interpreter REQUIRED)
# A release published is added to the list.
foreach(version 1.0)
  set(name "frozen-${version}")
  set(release "${CMAKE_CURRENT_SOURCE_DIR}/${name}")
  add_test(NAME "abi_${name}_unchanged"
           COMMAND Python3::Interpreter "${CMAKE_CURRENT_SOURCE_DIR}/frozen_check.py"
                   "${release}/vmfer" "${PROJECT_SOURCE_DIR}/abi/vmfer")
  # The plain-C templates of examples/c-templates, compiled against the
  # frozen headers only.
  set(dir "${CMAKE_CURRENT_BINARY_DIR}/${name}")
  set(libs)
  foreach(kind env sampler algorithm)
    set(lib "${name}-c-${kind}")
    add_library(${lib} MODULE "${PROJECT_SOURCE_DIR}/examples/c-templates/${kind}.c")
    target_include_directories(${lib} PRIVATE "${release}")
    target_link_libraries(${lib} PRIVATE m)
    set_target_properties(${lib} PROPERTIES PREFIX "" C_STANDARD 11 C_EXTENSIONS OFF
      C_VISIBILITY_PRESET hidden LIBRARY_OUTPUT_DIRECTORY "${dir}")
    target_compile_options(${lib} PRIVATE -Wall -Wextra -Werror)
    list(APPEND libs ${lib})
  endforeach()
  add_custom_target(${name}_plugins ALL DEPENDS ${libs})
  add_test(NAME "abi_${name}_plugins_run"
           COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/frozen_plugins_test.sh"
                   "$<TARGET_FILE:vmfer>" "${dir}")
endforeach()
