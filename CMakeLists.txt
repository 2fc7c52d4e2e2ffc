cmake_minimum_required(VERSION 3.25)
project(vmfer VERSION 1.0.0 LANGUAGES C CXX)

# vmfer: a reinforcement-learning trainer whose algorithms, environments and
# replay samplers are shared-library plugins behind a stable C ABI (abi/).

option(VMFER_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(VMFER_BUILD_TESTS "Build the test suite" ON)
option(VMFER_BUILD_BENCH "Build the benchmarks in bench/" ON)
option(VMFER_WITH_MUJOCO "Build the MuJoCo environment plugins" ON)
option(VMFER_FUZZ "Build the fuzz targets with libFuzzer (needs clang)" OFF)
option(VMFER_WITH_MPI "Build MPI support for sweeps" ON)
option(VMFER_PYTHON "Build the Python package (python/) when Python, NumPy and pybind11 are found" ON)

# Release unless told otherwise; as a subproject (add_subdirectory), the
# enclosing project's build type stands, set or not.
if(PROJECT_IS_TOP_LEVEL AND NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

include(GNUInstallDirs)

# The layout of the build tree mirrors the install tree, so that the host finds
# its plugins relative to its own executable in both. Every path of the
# tree is taken from PROJECT_SOURCE_DIR and PROJECT_BINARY_DIR (or the
# current folder's), not from the top of the whole build, so that the tree
# also builds as a subproject of another (tests/embed).
set(VMFER_PLUGIN_SUBDIR "${CMAKE_INSTALL_LIBDIR}/vmfer/plugins")
if(NOT PROJECT_IS_TOP_LEVEL)
  # The enclosing project's own vmfer_add_plugin() calls install beside ours.
  set(VMFER_PLUGIN_SUBDIR "${VMFER_PLUGIN_SUBDIR}" PARENT_SCOPE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/${CMAKE_INSTALL_BINDIR}")
set(VMFER_PLUGIN_OUTPUT_DIR "${PROJECT_BINARY_DIR}/${VMFER_PLUGIN_SUBDIR}")

add_compile_options(-Wall -Wextra)
if(VMFER_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "VMFER_FUZZ needs clang (-DCMAKE_CXX_COMPILER=clang++)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(VMFER_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Threads REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)

# MPI (Open MPI): `vmfer sweep` under mpirun/srun shares a sweep's runs among
# the ranks. Without it, sweeps run on one machine. Only the C API is used.
set(VMFER_HAVE_MPI OFF)
if(VMFER_WITH_MPI)
  set(MPI_CXX_SKIP_MPICXX ON CACHE BOOL "Leave out the MPI C++ bindings")
  find_package(MPI COMPONENTS CXX)
  if(MPI_CXX_FOUND)
    set(VMFER_HAVE_MPI ON)
  else()
    message(STATUS "MPI not found: vmfer sweep runs on one machine only "
                   "(libopenmpi-dev adds mpirun/srun support)")
  endif()
endif()

# abi/: the C headers, nothing else.
add_library(vmfer_abi INTERFACE)
add_library(vmfer::abi ALIAS vmfer_abi)
target_include_directories(vmfer_abi INTERFACE
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/abi>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(vmfer_abi INTERFACE c_std_11)
set_target_properties(vmfer_abi PROPERTIES EXPORT_NAME abi)

# sdk/: header-only C++ helpers for plugin authors (depends on abi/ only).
add_library(vmfer_sdk INTERFACE)
add_library(vmfer::sdk ALIAS vmfer_sdk)
target_include_directories(vmfer_sdk INTERFACE
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/sdk>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(vmfer_sdk INTERFACE vmfer_abi)
target_compile_features(vmfer_sdk INTERFACE cxx_std_17)
set_target_properties(vmfer_sdk PROPERTIES EXPORT_NAME sdk)

# vmfer_add_plugin() and the usage requirements of vmfer::nn: the same files
# serve this tree and the installed package (cmake/vmferConfig.cmake.in).
include("${PROJECT_SOURCE_DIR}/cmake/VmferPlugin.cmake")
include("${PROJECT_SOURCE_DIR}/cmake/VmferNN.cmake")

# vmfer::nn: the header-only network core of the SDK (sdk/vmfer/sdk/nn/)
# with Eigen 3.4 on Debian's OpenBLAS as its BLAS backend, defined once for
# the whole tree (the installed package defines the same target). Found
# here, Eigen3::Eigen is seen by every folder of the tree.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_library(VMFER_OPENBLAS_LIBRARY NAMES openblas REQUIRED)
add_library(vmfer_nn INTERFACE)
add_library(vmfer::nn ALIAS vmfer_nn)
target_link_libraries(vmfer_nn INTERFACE vmfer::sdk)
vmfer_nn_requirements(vmfer_nn "${VMFER_OPENBLAS_LIBRARY}")

add_subdirectory(host)
add_subdirectory(plugins)
# The Python package over the host's core (docs/python.md), when its
# dependencies are found; before tests/, whose python/ folder tests it.
if(VMFER_PYTHON)
  add_subdirectory(python)
endif()

if(VMFER_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(VMFER_BUILD_BENCH AND EXISTS "${PROJECT_SOURCE_DIR}/bench/CMakeLists.txt")
  add_subdirectory(bench)
endif()

install(DIRECTORY abi/vmfer DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY sdk/vmfer DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

# The CMake package: find_package(vmfer 1.0) in a project of its own gives
# vmfer::abi, vmfer::sdk, vmfer::nn, vmfer_add_plugin(), VMFER_PLUGIN_DIR and
# VMFER_EXECUTABLE (docs/plugin-guide.md; examples/ are such projects).
include(CMakePackageConfigHelpers)
set(VMFER_CMAKE_DIR "${CMAKE_INSTALL_LIBDIR}/cmake/vmfer")
set(VMFER_EXECUTABLE_PATH "${CMAKE_INSTALL_BINDIR}/vmfer")
install(TARGETS vmfer_abi vmfer_sdk EXPORT vmferTargets)
install(EXPORT vmferTargets NAMESPACE vmfer:: FILE vmferTargets.cmake
        DESTINATION ${VMFER_CMAKE_DIR})
configure_package_config_file(cmake/vmferConfig.cmake.in
  "${PROJECT_BINARY_DIR}/cmake/vmferConfig.cmake"
  INSTALL_DESTINATION ${VMFER_CMAKE_DIR}
  PATH_VARS VMFER_PLUGIN_SUBDIR VMFER_EXECUTABLE_PATH)
write_basic_package_version_file("${PROJECT_BINARY_DIR}/cmake/vmferConfigVersion.cmake"
  COMPATIBILITY SameMajorVersion)
install(FILES "${PROJECT_BINARY_DIR}/cmake/vmferConfig.cmake"
              "${PROJECT_BINARY_DIR}/cmake/vmferConfigVersion.cmake"
              cmake/VmferPlugin.cmake cmake/VmferNN.cmake
        DESTINATION ${VMFER_CMAKE_DIR})
