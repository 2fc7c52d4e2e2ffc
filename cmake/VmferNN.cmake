# vmfer_nn_requirements(TARGET OPENBLAS_LIBRARY)
#
# Gives the INTERFACE target TARGET the usage requirements of vmfer::nn, the
# header-only neural-network core of the SDK (vmfer/sdk/nn/): Eigen 3.4
# (Eigen3::Eigen and Threads::Threads, found by the caller) on OpenBLAS as
# its BLAS backend, with the learner's compute threads (workers.hpp).
# Shared by the build tree (the top-level CMakeLists.txt) and the installed
# package (vmferConfig.cmake), so both build plugins with the same flags.
#
# EIGEN_USE_BLAS makes every Eigen product of the users of the target call
# sgemm_/sgemv_; the MLP layers call sgemm_ directly (beta = 0).
function(vmfer_nn_requirements target openblas)
  target_link_libraries(${target} INTERFACE Eigen3::Eigen "${openblas}"
                        Threads::Threads)
  target_compile_definitions(${target} INTERFACE EIGEN_USE_BLAS)
  # std::sqrt never sees a negative argument here (Adam's second moment);
  # without errno handling GCC vectorises the optimiser and Polyak loops.
  target_compile_options(${target} INTERFACE -fno-math-errno)
endfunction()
