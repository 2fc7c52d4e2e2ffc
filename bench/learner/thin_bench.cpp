// thin_bench: the products of a layer with few outputs, timed as sgemm_
// calls and as the SDK's thin kernels (sdk/vmfer/sdk/nn/kernels.hpp), at
// the shapes of an output layer on 256 hidden units and a batch of 256.
// It gives the limits kThinForward, kThinWeightGrad and kThinChain of
// sdk/vmfer/sdk/nn/mlp.hpp: the widths up to which a kernel beats sgemm_.
//
//   thin_bench [--hidden H] [--batch N] [--repeat R]
//
// For m outputs (1 .. 16):
//   forward:     Y = W A (m x N, W m x H), as dots() of W^T;
//   weight grad: dW = G A^T (m x H, k = N), as thin_weight_grad() (plus the
//                transpose into W's layout when m > 1, as Mlp does);
//   chain:       (W^T G) .* [A > 0] with the bias row sums, as sgemm_ and
//                relu_mask(), and as thin_chain();
//   input dW:    the weight gradient of a first layer of m inputs, dW = G
//                X^T (H x m, k = N), as thin_weight_grad() with the roles of
//                G and X exchanged (its result is then in W's layout).
// Each figure is the best of R timed windows of 200 calls, in microseconds
// per call, one BLAS thread, operands in the cache (as within a pass).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include <vmfer/sdk/nn/blas.hpp>
#include <vmfer/sdk/nn/kernels.hpp>
#include <vmfer/sdk/rng.hpp>

using namespace vmfer::sdk;
using Clock = std::chrono::steady_clock;

namespace {

template <class F>
double micros(F &&f, int repeat) {
  for (int i = 0; i < 50; ++i) f();
  double best = 1e30;
  for (int r = 0; r < repeat; ++r) {
    const auto t0 = Clock::now();
    for (int i = 0; i < 200; ++i) f();
    const double s = std::chrono::duration<double>(Clock::now() - t0).count();
    best = std::min(best, s / 200);
  }
  return best * 1e6;
}

}  // namespace

int main(int argc, char **argv) {
  int hidden = 256, batch = 256, repeat = 7;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--hidden"))
      hidden = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--batch"))
      batch = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--repeat"))
      repeat = std::atoi(argv[i + 1]);
    else {
      std::fprintf(stderr,
                   "usage: thin_bench [--hidden H] [--batch N] [--repeat R]\n");
      return 2;
    }
  }
  if (hidden < 1 || batch < 1 || repeat < 1) {
    std::fprintf(stderr, "thin_bench: sizes and repeat must be >= 1\n");
    return 2;
  }
  nn::set_blas_threads(1);
  const int h = hidden, n = batch, max_m = 28;
  Rng rng(3);
  auto random = [&](std::size_t count) {
    std::vector<float> v(count);
    for (float &x : v) x = float(rng.normal());
    return v;
  };
  const std::vector<float> w = random(std::size_t(max_m) * h),
                           a = random(std::size_t(h) * n),
                           g = random(std::size_t(max_m) * n);
  std::vector<float> out(std::size_t(h) * n), wt(std::size_t(h) * max_m),
      dw(std::size_t(h) * max_m), db(h);
  std::printf("BLAS core: %s; hidden %d, batch %d; us per call (best of %d)\n",
              nn::blas_corename(), h, n, repeat);
  std::printf("%3s  %9s %9s  %9s %9s  %9s %9s  %9s %9s\n", "m", "fwd gemm",
              "dots", "dW gemm", "thin", "chain gemm", "thin", "in-dW gemm",
              "thin");
  for (int m = 1; m <= max_m; m += m < 16 ? 1 : 4) {
    const double fwd_gemm = micros(
        [&] {
          nn::gemm(false, false, m, n, h, 1.0f, w.data(), m, a.data(), h, 0.0f,
                   out.data(), m);
        },
        repeat);
    const double fwd_dots = micros(
        [&] {
          nn::kernels::dots(m, n, h, wt.data(), h, a.data(), h, nullptr,
                            out.data(), m);
        },
        repeat);
    const double dw_gemm = micros(
        [&] {
          nn::gemm(false, true, m, h, n, 1.0f, g.data(), m, a.data(), h, 0.0f,
                   dw.data(), m);
        },
        repeat);
    const double dw_thin = micros(
        [&] {
          nn::kernels::thin_weight_grad(m, h, n, g.data(), a.data(), h,
                                        wt.data(), h);
          if (m > 1)
            for (int c = 0; c < h; ++c)
              for (int r = 0; r < m; ++r)
                dw[r + std::size_t(c) * m] = wt[c + std::size_t(r) * h];
        },
        repeat);
    const double chain_gemm = micros(
        [&] {
          nn::gemm(true, false, h, n, m, 1.0f, w.data(), m, g.data(), m, 0.0f,
                   out.data(), h);
          nn::kernels::relu_mask(out.data(), a.data(), h, n, db.data());
        },
        repeat);
    const double chain_thin = micros(
        [&] {
          nn::kernels::thin_chain(h, n, m, wt.data(), g.data(), a.data(),
                                  out.data(), db.data());
        },
        repeat);
    const double in_gemm = micros(
        [&] {
          nn::gemm(false, true, h, m, n, 1.0f, a.data(), h, g.data(), m, 0.0f,
                   dw.data(), h);
        },
        repeat);
    const double in_thin = micros(
        [&] {
          nn::kernels::thin_weight_grad(m, h, n, g.data(), a.data(), h,
                                        dw.data(), h);
        },
        repeat);
    std::printf("%3d  %9.2f %9.2f  %9.2f %9.2f  %10.2f %9.2f  %10.2f %9.2f\n",
                m, fwd_gemm, fwd_dots, dw_gemm, dw_thin, chain_gemm, chain_thin,
                in_gemm, in_thin);
  }
  return 0;
}
