// vmfer/sdk/nn/blas.hpp -- the BLAS calls of the neural-network core.
//
// Eigen 3.4 is built with EIGEN_USE_BLAS (set by the vmfer::nn CMake target)
// so that its products run on Debian's OpenBLAS: for the 256 x 256 x 256
// float products of TD3/SAC networks that is several times faster than
// Eigen's own kernels (docs/performance.md). The layers call sgemm_ directly
// to choose beta = 0 (Eigen's `dst = A * B` first zeroes dst, one extra pass).
//
// Every matrix is column-major; a batch of n vectors of size d is a d x n
// matrix with leading dimension d: the n x d buffer, sample-major, of
// vmfer_batch_t and of the SDK's layouts (vmfer/sdk/algorithm.hpp, Layouts).
#pragma once

#ifndef EIGEN_USE_BLAS
#error "vmfer/sdk/nn needs EIGEN_USE_BLAS: link the vmfer::nn CMake target"
#endif

#include <Eigen/Core>

// OpenBLAS's own controls (not in the reference BLAS interface). The thread
// count is process-wide: an algorithm sets it from its setup's num_threads,
// since Debian's pthread build otherwise starts one thread per core, which
// costs more than it gives at these sizes.
extern "C" {
void openblas_set_num_threads(int num_threads);
int openblas_get_num_threads(void);
char *openblas_get_corename(void);
}

namespace vmfer::sdk::nn {

/// A column-major float matrix, features x batch for a batch.
using Matrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic>;
/// Views of plain buffers as Eigen matrices (no copy).
using MatrixMap = Eigen::Map<Matrix>;
using ConstMatrixMap = Eigen::Map<const Matrix>;

/// C = alpha * op(A) * op(B) + beta * C, column-major, op(X) = X or X^T.
/// op(A) is m x k, op(B) is k x n, C is m x n.
inline void gemm(bool trans_a, bool trans_b, int m, int n, int k, float alpha,
                 const float *a, int lda, const float *b, int ldb, float beta,
                 float *c, int ldc) {
  const char ta = trans_a ? 'T' : 'N';
  const char tb = trans_b ? 'T' : 'N';
  sgemm_(&ta, &tb, &m, &n, &k, &alpha, a, &lda, b, &ldb, &beta, c, &ldc);
}

/// Sets the number of BLAS threads (>= 1) for the whole process.
inline void set_blas_threads(int n) { openblas_set_num_threads(n < 1 ? 1 : n); }

/// The OpenBLAS kernel family that runs (e.g. "Haswell", "SkylakeX").
inline const char *blas_corename() {
  const char *name = openblas_get_corename();
  return name ? name : "unknown";
}

}  // namespace vmfer::sdk::nn
