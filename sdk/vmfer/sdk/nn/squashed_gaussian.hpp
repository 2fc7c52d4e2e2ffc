// vmfer/sdk/nn/squashed_gaussian.hpp -- the tanh-squashed Gaussian policy
// head of SAC (Haarnoja et al. 2018, appendix C), batched.
//
// The policy network's output H (n x 2A) holds, for each sample, the mean m
// (entries 0..A-1) and the log standard deviation (entries A..2A-1), clamped
// to [-20, 2]. With
// reparameterisation noise eps ~ N(0, I):
//
//   u = m + sigma .* eps,  sigma = exp(clamp(l)),  t = tanh(u)
//   a = center + scale .* t                               (the action box)
//   log pi(a|s) = sum_j [ -eps_j^2/2 - l_j - log(2 pi)/2 - log(1 - t_j^2) ]
//
// with log(1 - tanh(u)^2) = 2 (log 2 - u - softplus(-2u)) for stability.
// The density is that of the squashed sample t in (-1, 1)^A: the constant
// log-Jacobian of the affine map to the action box is left out, so the
// entropy target -|A| means the same for every box.
//
// backward turns dL/da (n x A) and dL/dlogpi (n) into dL/dH (n x 2A),
// holding eps fixed (the reparameterisation trick):
//
//   dL/du_j = dL/da_j * scale_j * (1 - t_j^2) + dL/dlogpi * 2 t_j
//   dL/dm_j = dL/du_j
//   dL/dl_j = (dL/du_j * sigma_j * eps_j - dL/dlogpi) * [l_j not clamped]
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

#include "../rng.hpp"

namespace vmfer::sdk::nn {

class SquashedGaussian {
 public:
  static constexpr float kLogStdMin = -20.0f;
  static constexpr float kLogStdMax = 2.0f;

  SquashedGaussian() = default;
  SquashedGaussian(int action_dim, int max_batch, std::vector<float> scale,
                   std::vector<float> center)
      : a_(action_dim),
        scale_(std::move(scale)),
        center_(std::move(center)),
        eps_(std::size_t(action_dim) * max_batch, 0.0f),
        t_(std::size_t(action_dim) * max_batch, 0.0f),
        sigma_(std::size_t(action_dim) * max_batch, 0.0f) {}

  /// Draws a = center + scale .* tanh(m + sigma .* eps) for n samples of head
  /// (n x 2A); writes action_out (n x A) and, if not nullptr, logp_out (n).
  /// Keeps eps, t and sigma for backward.
  void sample(const float *head, int n, Rng &rng, float *action_out,
              float *logp_out) {
    const double half_log_2pi = 0.5 * std::log(2.0 * M_PI);
    const int A = a_;
    for (int i = 0; i < n; ++i) {
      const float *h = head + std::size_t(i) * 2 * A;
      double logp = 0;
      for (int j = 0; j < A; ++j) {
        const std::size_t at = std::size_t(i) * A + j;
        const float l = std::clamp(h[A + j], kLogStdMin, kLogStdMax);
        const float sigma = std::exp(l);
        const float e = float(rng.normal());
        const float u = h[j] + sigma * e;
        const float t = std::tanh(u);
        eps_[at] = e;
        sigma_[at] = sigma;
        t_[at] = t;
        action_out[at] = center_[j] + scale_[j] * t;
        // log(1 - tanh(u)^2) = 2 (log 2 - u - softplus(-2u))
        const double softplus =
            std::log1p(std::exp(-2.0 * std::fabs(u))) + std::max(-2.0 * u, 0.0);
        const double log_jac = 2.0 * (M_LN2 - u - softplus);
        logp += -0.5 * double(e) * e - l - half_log_2pi - log_jac;
      }
      if (logp_out) logp_out[i] = float(logp);
    }
  }

  /// The evaluation action center + scale .* tanh(m).
  void mean_action(const float *head, int n, float *action_out) const {
    const int A = a_;
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < A; ++j)
        action_out[std::size_t(i) * A + j] =
            center_[j] +
            scale_[j] * std::tanh(head[std::size_t(i) * 2 * A + j]);
  }

  /// dL/dH (n x 2A) of the last sample(head, n) from dl_da (n x A) and
  /// dl_dlogp (n).
  void backward(const float *head, int n, const float *dl_da,
                const float *dl_dlogp, float *dl_dhead) const {
    const int A = a_;
    for (int i = 0; i < n; ++i) {
      const float *h = head + std::size_t(i) * 2 * A;
      float *g = dl_dhead + std::size_t(i) * 2 * A;
      const float c = dl_dlogp[i];
      for (int j = 0; j < A; ++j) {
        const std::size_t at = std::size_t(i) * A + j;
        const float t = t_[at];
        const float du = dl_da[at] * scale_[j] * (1.0f - t * t) + c * 2.0f * t;
        g[j] = du;
        const float l = h[A + j];
        const bool free = l > kLogStdMin && l < kLogStdMax;
        g[A + j] = free ? du * sigma_[at] * eps_[at] - c : 0.0f;
      }
    }
  }

 private:
  int a_ = 0;
  std::vector<float> scale_, center_;
  std::vector<float> eps_, t_, sigma_;  // max_batch x A each
};

}  // namespace vmfer::sdk::nn
