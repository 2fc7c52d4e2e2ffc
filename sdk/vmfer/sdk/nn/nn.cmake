# The vmfer::nn CMake target of the build tree: the header-only
# neural-network core of the SDK (sdk/vmfer/sdk/nn/) with Eigen 3.4 on
# Debian's OpenBLAS as its BLAS backend (cmake/VmferNN.cmake has the flags).
#
#   include(${CMAKE_SOURCE_DIR}/sdk/vmfer/sdk/nn/nn.cmake)
#   vmfer_add_plugin(td3 SOURCES td3.cpp LIBRARIES vmfer::nn)
#
# Outside this tree, find_package(vmfer) gives the same target.
# find_package runs in every including directory because imported targets
# (Eigen3::Eigen) are local to the directory that found them.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)
find_library(VMFER_OPENBLAS_LIBRARY NAMES openblas REQUIRED)
if(NOT TARGET vmfer_nn)
  add_library(vmfer_nn INTERFACE)
  add_library(vmfer::nn ALIAS vmfer_nn)
  target_link_libraries(vmfer_nn INTERFACE vmfer::sdk)
  vmfer_nn_requirements(vmfer_nn "${VMFER_OPENBLAS_LIBRARY}")
endif()
