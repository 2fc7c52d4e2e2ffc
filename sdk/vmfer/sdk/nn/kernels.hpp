// vmfer/sdk/nn/kernels.hpp -- the loops of the neural-network core that are
// not BLAS products: element-wise passes (bias, ReLU, masks, Adam, Polyak)
// and the products with a dimension of only a few (the output layer of a
// critic or an actor, a first layer of a few inputs), which OpenBLAS's
// blocked kernels compute at a tenth to a half of their rate.
//
// Each kernel is written once as plain loops and compiled twice: for the
// x86-64 baseline (SSE2) and for AVX2, chosen at run time by the CPU. Neither
// contracts a multiply and an add into an FMA (AVX2 alone does not enable
// FMA) and no loop reorders a sum, so both give the same bits; the vector
// width only changes how many lanes run at once. A dot product, which a
// single chain would make slow, keeps kLanes partial sums combined in a
// fixed tree (dots()), so its result depends on the length of the sum only,
// never on the machine, the alignment of the data or the thread count.
//
// Shapes are column-major with explicit leading dimensions, as in blas.hpp.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstring>

namespace vmfer::sdk::nn::kernels {

// Every function here is inline (the AVX2 versions too: their target
// attribute does not make them so), so that the header can be included by
// every source file of a plugin: each translation unit emits the kernels it
// uses, and the linker keeps one copy. inline changes only the linkage, not
// the code: a caller without AVX2 never inlines an AVX2 function, and the
// bodies are inlined into both versions as before.
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define VMFER_NN_KERNEL_AVX2 __attribute__((target("avx2"))) inline
#define VMFER_NN_KERNEL_BODY __attribute__((always_inline)) inline
namespace detail {
/// Whether the CPU runs AVX2 (decided once per process).
inline bool has_avx2() {
  static const bool yes = __builtin_cpu_supports("avx2");
  return yes;
}
}  // namespace detail
// The public kernel name(...) calls name_avx2(...) or name_body(...).
#define VMFER_NN_DISPATCH(name, ...) \
  (detail::has_avx2() ? name##_avx2(__VA_ARGS__) : name##_body(__VA_ARGS__))
#else
#define VMFER_NN_KERNEL_AVX2 inline
#define VMFER_NN_KERNEL_BODY inline
#define VMFER_NN_DISPATCH(name, ...) name##_body(__VA_ARGS__)
#endif

// ---------------------------------------------------------------------------
// Element-wise passes over a d x n block (leading dimension d).

VMFER_NN_KERNEL_BODY void bias_relu_body(float *z, const float *b, int d,
                                         int n) {
  for (int j = 0; j < n; ++j) {
    float *col = z + std::size_t(j) * d;
    for (int r = 0; r < d; ++r) {
      const float v = col[r] + b[r];
      col[r] = v < 0.0f ? 0.0f : v;
    }
  }
}
VMFER_NN_KERNEL_AVX2 void bias_relu_avx2(float *z, const float *b, int d,
                                         int n) {
  bias_relu_body(z, b, d, n);
}
/// z <- max(z + b, 0), b added to every column (std::max's choice: a
/// negative zero and a NaN stay what they are).
inline void bias_relu(float *z, const float *b, int d, int n) {
  VMFER_NN_DISPATCH(bias_relu, z, b, d, n);
}

VMFER_NN_KERNEL_BODY void relu_body(float *z, std::size_t count) {
  for (std::size_t i = 0; i < count; ++i) z[i] = z[i] < 0.0f ? 0.0f : z[i];
}
VMFER_NN_KERNEL_AVX2 void relu_avx2(float *z, std::size_t count) {
  relu_body(z, count);
}
/// z <- max(z, 0) for count entries, as bias_relu().
inline void relu(float *z, std::size_t count) {
  VMFER_NN_DISPATCH(relu, z, count);
}

VMFER_NN_KERNEL_BODY void bias_add_body(float *z, const float *b, int d,
                                        int n) {
  for (int j = 0; j < n; ++j) {
    float *col = z + std::size_t(j) * d;
    for (int r = 0; r < d; ++r) col[r] += b[r];
  }
}
VMFER_NN_KERNEL_AVX2 void bias_add_avx2(float *z, const float *b, int d,
                                        int n) {
  bias_add_body(z, b, d, n);
}
/// z <- z + b, b added to every column.
inline void bias_add(float *z, const float *b, int d, int n) {
  VMFER_NN_DISPATCH(bias_add, z, b, d, n);
}

VMFER_NN_KERNEL_BODY void relu_mask_body(float *g, const float *a, int d, int n,
                                         float *db) {
  if (db)
    for (int r = 0; r < d; ++r) db[r] = 0.0f;
  for (int j = 0; j < n; ++j) {
    float *col = g + std::size_t(j) * d;
    const float *acol = a + std::size_t(j) * d;
    if (db) {
      for (int r = 0; r < d; ++r) {
        const float v = acol[r] > 0.0f ? col[r] : 0.0f;
        col[r] = v;
        db[r] += v;
      }
    } else {
      for (int r = 0; r < d; ++r) col[r] = acol[r] > 0.0f ? col[r] : 0.0f;
    }
  }
}
VMFER_NN_KERNEL_AVX2 void relu_mask_avx2(float *g, const float *a, int d, int n,
                                         float *db) {
  relu_mask_body(g, a, d, n, db);
}
/// g <- g .* [a > 0]; with db (nullptr: none), also db = the row sums of
/// the masked g, summed over the columns in order.
inline void relu_mask(float *g, const float *a, int d, int n, float *db) {
  VMFER_NN_DISPATCH(relu_mask, g, a, d, n, db);
}

VMFER_NN_KERNEL_BODY void row_sums_body(const float *g, int d, int n,
                                        float *out) {
  for (int r = 0; r < d; ++r) out[r] = 0.0f;
  for (int j = 0; j < n; ++j) {
    const float *col = g + std::size_t(j) * d;
    for (int r = 0; r < d; ++r) out[r] += col[r];
  }
}
VMFER_NN_KERNEL_AVX2 void row_sums_avx2(const float *g, int d, int n,
                                        float *out) {
  row_sums_body(g, d, n, out);
}
/// out = g 1: each row summed over the columns j = 0 .. n-1 in order.
inline void row_sums(const float *g, int d, int n, float *out) {
  VMFER_NN_DISPATCH(row_sums, g, d, n, out);
}

// ---------------------------------------------------------------------------
// Optimiser passes over plain parameter arrays.

/// The constants of one Adam step (adam.hpp has the formula).
struct AdamStep {
  float beta1, beta2, one_minus_beta1, one_minus_beta2, eps;
  float step_size;     ///< lr / (1 - beta1^t)
  float inv_sqrt_bc2;  ///< 1 / sqrt(1 - beta2^t)
};

VMFER_NN_KERNEL_BODY void adam_body(float *p, const float *g, float *m,
                                    float *v, std::size_t count, AdamStep s) {
  for (std::size_t i = 0; i < count; ++i) {
    const float gi = g[i];
    const float mi = s.beta1 * m[i] + s.one_minus_beta1 * gi;
    const float vi = s.beta2 * v[i] + s.one_minus_beta2 * gi * gi;
    m[i] = mi;
    v[i] = vi;
    p[i] -= s.step_size * mi / (std::sqrt(vi) * s.inv_sqrt_bc2 + s.eps);
  }
}
VMFER_NN_KERNEL_AVX2 void adam_avx2(float *p, const float *g, float *m,
                                    float *v, std::size_t count, AdamStep s) {
  adam_body(p, g, m, v, count, s);
}
/// One Adam step of count entries: moments m, v and parameters p from
/// gradients g.
inline void adam(float *p, const float *g, float *m, float *v,
                 std::size_t count, AdamStep s) {
  VMFER_NN_DISPATCH(adam, p, g, m, v, count, s);
}

VMFER_NN_KERNEL_BODY void polyak_body(float *t, const float *s,
                                      std::size_t count, float tau) {
  const float keep = 1.0f - tau;
  for (std::size_t i = 0; i < count; ++i) t[i] = keep * t[i] + tau * s[i];
}
VMFER_NN_KERNEL_AVX2 void polyak_avx2(float *t, const float *s,
                                      std::size_t count, float tau) {
  polyak_body(t, s, count, tau);
}
/// t <- (1 - tau) t + tau s for count entries.
inline void polyak(float *t, const float *s, std::size_t count, float tau) {
  VMFER_NN_DISPATCH(polyak, t, s, count, tau);
}

// ---------------------------------------------------------------------------
// Products with a thin dimension.

namespace detail {
// Eight floats, one ymm register under AVX2 and two xmm registers otherwise;
// only ever a local of an inlined body (no vector crosses a call).
typedef float Vec8 __attribute__((vector_size(32)));
#define VMFER_NN_LOAD8(v, p) std::memcpy(&(v), (p), sizeof(detail::Vec8))
#define VMFER_NN_STORE8(p, v) std::memcpy((p), &(v), sizeof(detail::Vec8))
// The fixed combination of eight partial sums: pairwise, l + 4, + 2, + 1.
VMFER_NN_KERNEL_BODY float sum_lanes(const float *t) {
  return ((t[0] + t[4]) + (t[2] + t[6])) + ((t[1] + t[5]) + (t[3] + t[7]));
}
}  // namespace detail

/// A dot product of length k keeps kLanes partial sums: lane l sums the
/// terms r = l mod kLanes of the leading multiple of kLanes, in order; the
/// lanes are combined pairwise ((0 + 4) + (2 + 6)) + ((1 + 5) + (3 + 7)) and
/// the remaining terms are added after, in order.
constexpr int kLanes = 8;

// kI dot products of length k against kJ columns at once (kI x kJ
// results): each loaded vector serves every result that uses it.
template <int kI, int kJ>
VMFER_NN_KERNEL_BODY void dot_tile(const float *w, int ldw, const float *x,
                                   int ldx, int k, const float *bias,
                                   float *out, int ldo) {
  using detail::Vec8;
  static_assert(kLanes == 8, "one Vec8 per partial sum, sum_lanes() of 8");
  Vec8 acc[kI][kJ];
  for (int i = 0; i < kI; ++i)
    for (int j = 0; j < kJ; ++j) acc[i][j] = Vec8{};
  const int lead = k - k % kLanes;
  for (int r = 0; r < lead; r += kLanes) {
    Vec8 xv[kJ];
    for (int j = 0; j < kJ; ++j)
      VMFER_NN_LOAD8(xv[j], x + std::size_t(j) * ldx + r);
    for (int i = 0; i < kI; ++i) {
      Vec8 wv;
      VMFER_NN_LOAD8(wv, w + std::size_t(i) * ldw + r);
      for (int j = 0; j < kJ; ++j) acc[i][j] += wv * xv[j];
    }
  }
  for (int i = 0; i < kI; ++i)
    for (int j = 0; j < kJ; ++j) {
      float t[kLanes];
      VMFER_NN_STORE8(t, acc[i][j]);
      float s = detail::sum_lanes(t);
      for (int r = lead; r < k; ++r)
        s += w[std::size_t(i) * ldw + r] * x[std::size_t(j) * ldx + r];
      if (bias) s += bias[i];
      out[std::size_t(j) * ldo + i] = s;
    }
}

// The results of rows [i, i + kI) for every column, kJ columns at a time.
template <int kI, int kJ>
VMFER_NN_KERNEL_BODY void dot_rows(int i, int n, int k, const float *w, int ldw,
                                   const float *x, int ldx, const float *bias,
                                   float *out, int ldo) {
  const float *wi = w + std::size_t(i) * ldw;
  const float *bi = bias ? bias + i : nullptr;
  int j = 0;
  for (; j + kJ <= n; j += kJ)
    dot_tile<kI, kJ>(wi, ldw, x + std::size_t(j) * ldx, ldx, k, bi,
                     out + std::size_t(j) * ldo + i, ldo);
  for (; j < n; ++j)
    dot_tile<kI, 1>(wi, ldw, x + std::size_t(j) * ldx, ldx, k, bi,
                    out + std::size_t(j) * ldo + i, ldo);
}

VMFER_NN_KERNEL_BODY void dots_body(int m, int n, int k, const float *w,
                                    int ldw, const float *x, int ldx,
                                    const float *bias, float *out, int ldo) {
  int i = 0;
  for (; i + 4 <= m; i += 4)
    dot_rows<4, 2>(i, n, k, w, ldw, x, ldx, bias, out, ldo);
  switch (m - i) {
    case 3:
      dot_rows<3, 2>(i, n, k, w, ldw, x, ldx, bias, out, ldo);
      break;
    case 2:
      dot_rows<2, 2>(i, n, k, w, ldw, x, ldx, bias, out, ldo);
      break;
    case 1:
      dot_rows<1, 2>(i, n, k, w, ldw, x, ldx, bias, out, ldo);
      break;
    default:
      break;
  }
}
VMFER_NN_KERNEL_AVX2 void dots_avx2(int m, int n, int k, const float *w,
                                    int ldw, const float *x, int ldx,
                                    const float *bias, float *out, int ldo) {
  dots_body(m, n, k, w, ldw, x, ldx, bias, out, ldo);
}
/// out = W^T X (+ bias in every column), m x n: out[i, j] = sum_{r < k}
/// w[r + i ldw] x[r + j ldx] (+ bias[i]), each sum as kLanes describes and
/// the bias added last. W^T's rows (the columns of w) are contiguous: for a
/// layer of m outputs, w is its weight matrix transposed.
inline void dots(int m, int n, int k, const float *w, int ldw, const float *x,
                 int ldx, const float *bias, float *out, int ldo) {
  VMFER_NN_DISPATCH(dots, m, n, k, w, ldw, x, ldx, bias, out, ldo);
}

// The weight gradient of the rows [c, c + 8 kB) for kM outputs.
template <int kM, int kB>
VMFER_NN_KERNEL_BODY void weight_grad_tile(int c, int ldd, int n,
                                           const float *g, int m,
                                           const float *a, int lda,
                                           float *dwt) {
  using detail::Vec8;
  Vec8 acc[kM][kB];
  for (int i = 0; i < kM; ++i)
    for (int b = 0; b < kB; ++b) acc[i][b] = Vec8{};
  for (int j = 0; j < n; ++j) {
    Vec8 av[kB];
    for (int b = 0; b < kB; ++b)
      VMFER_NN_LOAD8(av[b], a + std::size_t(j) * lda + c + 8 * b);
    for (int i = 0; i < kM; ++i) {
      const float gij = g[std::size_t(j) * m + i];
      for (int b = 0; b < kB; ++b) acc[i][b] += gij * av[b];
    }
  }
  for (int i = 0; i < kM; ++i)
    for (int b = 0; b < kB; ++b)
      VMFER_NN_STORE8(dwt + std::size_t(i) * ldd + c + 8 * b, acc[i][b]);
}

// The weight gradient of outputs [i0, i0 + kM): whole vector blocks, then
// the rows past the last multiple of 8 one by one.
template <int kM>
VMFER_NN_KERNEL_BODY void weight_grad_rows(int i0, int cols, int n,
                                           const float *g, int m,
                                           const float *a, int lda, float *dwt,
                                           int ldd) {
  const float *gi = g + i0;
  float *di = dwt + std::size_t(i0) * ldd;
  int c = 0;
  for (; c + 16 <= cols; c += 16)
    weight_grad_tile<kM, 2>(c, ldd, n, gi, m, a, lda, di);
  for (; c + 8 <= cols; c += 8)
    weight_grad_tile<kM, 1>(c, ldd, n, gi, m, a, lda, di);
  for (; c < cols; ++c)
    for (int i = 0; i < kM; ++i) {
      float s = 0.0f;
      for (int j = 0; j < n; ++j)
        s += gi[std::size_t(j) * m + i] * a[std::size_t(j) * lda + c];
      di[std::size_t(i) * ldd + c] = s;
    }
}

VMFER_NN_KERNEL_BODY void thin_weight_grad_body(int m, int cols, int n,
                                                const float *g, const float *a,
                                                int lda, float *dwt, int ldd) {
  int i = 0;
  for (; i + 4 <= m; i += 4)
    weight_grad_rows<4>(i, cols, n, g, m, a, lda, dwt, ldd);
  switch (m - i) {
    case 3:
      weight_grad_rows<3>(i, cols, n, g, m, a, lda, dwt, ldd);
      break;
    case 2:
      weight_grad_rows<2>(i, cols, n, g, m, a, lda, dwt, ldd);
      break;
    case 1:
      weight_grad_rows<1>(i, cols, n, g, m, a, lda, dwt, ldd);
      break;
    default:
      break;
  }
}
VMFER_NN_KERNEL_AVX2 void thin_weight_grad_avx2(int m, int cols, int n,
                                                const float *g, const float *a,
                                                int lda, float *dwt, int ldd) {
  thin_weight_grad_body(m, cols, n, g, a, lda, dwt, ldd);
}
/// dW^T = A G^T for a layer of m outputs and cols inputs: dwt[c + i ldd] =
/// sum_{j < n} g[i + j m] a[c + j lda], summed over j in order (g is m x n,
/// a cols x n; dwt is the weight gradient transposed, cols x m).
inline void thin_weight_grad(int m, int cols, int n, const float *g,
                             const float *a, int lda, float *dwt, int ldd) {
  VMFER_NN_DISPATCH(thin_weight_grad, m, cols, n, g, a, lda, dwt, ldd);
}

VMFER_NN_KERNEL_BODY void thin_chain_body(int cols, int n, int m,
                                          const float *wt, const float *g,
                                          const float *mask, float *out,
                                          float *db) {
  using detail::Vec8;
  if (db)
    for (int c = 0; c < cols; ++c) db[c] = 0.0f;
  const int lead = cols - cols % 8;
  for (int j = 0; j < n; ++j) {
    const float *gj = g + std::size_t(j) * m;
    const float *aj = mask + std::size_t(j) * cols;
    float *oj = out + std::size_t(j) * cols;
    for (int c = 0; c < lead; c += 8) {
      Vec8 w, s, a;
      VMFER_NN_LOAD8(w, wt + c);
      s = w * gj[0];
      for (int i = 1; i < m; ++i) {
        VMFER_NN_LOAD8(w, wt + std::size_t(i) * cols + c);
        s += w * gj[i];
      }
      VMFER_NN_LOAD8(a, aj + c);
      s = a > 0.0f ? s : Vec8{};
      VMFER_NN_STORE8(oj + c, s);
      if (db) {
        Vec8 d;
        VMFER_NN_LOAD8(d, db + c);
        d += s;
        VMFER_NN_STORE8(db + c, d);
      }
    }
    for (int c = lead; c < cols; ++c) {
      float s = wt[c] * gj[0];
      for (int i = 1; i < m; ++i) s += wt[std::size_t(i) * cols + c] * gj[i];
      s = aj[c] > 0.0f ? s : 0.0f;
      oj[c] = s;
      if (db) db[c] += s;
    }
  }
}
VMFER_NN_KERNEL_AVX2 void thin_chain_avx2(int cols, int n, int m,
                                          const float *wt, const float *g,
                                          const float *mask, float *out,
                                          float *db) {
  thin_chain_body(cols, n, m, wt, g, mask, out, db);
}
/// The backward step through a layer of m outputs into a ReLU layer of cols
/// units: out = (W^T G) .* [mask > 0], cols x n, with out[c, j] = sum_{i <
/// m} wt[c + i cols] g[i + j m] summed over i in order (wt = W^T, cols x m;
/// g is m x n); with db (nullptr: none), also db = the row sums of out over
/// the columns in order.
inline void thin_chain(int cols, int n, int m, const float *wt, const float *g,
                       const float *mask, float *out, float *db) {
  VMFER_NN_DISPATCH(thin_chain, cols, n, m, wt, g, mask, out, db);
}

#undef VMFER_NN_LOAD8
#undef VMFER_NN_STORE8
#undef VMFER_NN_DISPATCH
#undef VMFER_NN_KERNEL_BODY
#undef VMFER_NN_KERNEL_AVX2

}  // namespace vmfer::sdk::nn::kernels
