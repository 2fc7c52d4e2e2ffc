// vmfer/sdk/replay/vmf.hpp -- von Mises-Fisher statistics of the action
// gradients of a critic ensemble (vMFER, Zhu et al. 2024, Sec. 4).
//
// For one transition s_j and K critics, g_k = dQ_k(s_j, a)/da at the actor's
// action (a vector in R^d). The K unit directions are treated as samples of
// a vMF distribution on the sphere S^(d-1):
//
//   x_k   = g_k / (||g_k|| + 1e-9)             unit direction (0 for g_k = 0)
//   xbar  = (1/K) sum_k x_k                    mean resultant vector
//   R     = ||xbar||  in [0, 1]                mean resultant length
//   mu    = xbar / R  (0 when R = 0)           mean direction
//   kappa = R (d - R^2) / (1 - R^2)            concentration (Sra 2012 /
//                                              Banerjee et al. 2005 approx.)
//
// and the resampling priority of the uncertainty variant (paper Eq. 1) is
//
//   p_j = exp(R mu . x) = exp(xbar . x)
//
// with x the unit vector of the gradient that drives the actor loss,
// g = sum_k w_k g_k for the critics' weights w_k in the actor loss
// (vmfer/feedback/actor-weights.h: TD3 w = e_1, SAC e_argmin, REDQ 1/K). For
// a one-hot w this is x_k of the driving critic, bit for bit. For K = 2 and
// one-hot w, p = exp((1 + cos theta)/2) in [1, e]; in general
// p in [exp((2 - K)/K), e].
//
// Guard at R -> 1 (all K directions equal): kappa diverges, so R is clamped
// to R_max with 1 - R_max^2 = kKappaFloor, giving at most about
// (d - 1) / kKappaFloor, finite and far above any kappa a real ensemble shows
// (d = 6, R = 0.99: kappa ~ 300). Computation is in double precision.
#pragma once

#include <cmath>
#include <cstdint>

namespace vmfer::sdk::replay {

/// The epsilon of x_k = g_k / (||g_k|| + eps), as in the reference code.
inline constexpr double kDirectionEps = 1e-9;
/// Smallest 1 - R^2 used in the kappa approximation (the R -> 1 guard).
inline constexpr double kKappaFloor = 1e-6;

/// vMF fit of one transition.
struct VmfStats {
  double r = 0.0;         ///< mean resultant length R in [0, 1]
  double kappa = 0.0;     ///< concentration (Sra approximation), >= 0
  double priority = 1.0;  ///< exp(xbar . x_driver), paper Eq. 1
};

/// kappa = R (d - R^2) / (1 - R^2) with R clamped to [0, R_max], where
/// 1 - R_max^2 = kKappaFloor. Clamping R (rather than only the denominator)
/// keeps kappa continuous and increasing in R for every d, including d = 1,
/// where the formula reduces to kappa = R.
inline double vmf_kappa(double r, std::uint32_t d) {
  if (!(r > 0.0)) return 0.0;
  double r2 = r * r;
  if (r2 > 1.0 - kKappaFloor) {
    r2 = 1.0 - kKappaFloor;
    r = std::sqrt(r2);
  }
  return r * (static_cast<double>(d) - r2) / (1.0 - r2);
}

/// Fits sample i of a critic-major gradient array (K x n x d floats, K =
/// num_critics: critic k, sample i starts at (k * n + i) * d; the layout of
/// vmfer_feedback_action_gradients.gradients). weights holds the sample's K
/// actor weights (w_k >= 0, summing to 1), or is nullptr for the first
/// critic alone. scratch holds 2 * d doubles (caller-owned, no allocation
/// here). When mu_out is not null it receives the mean direction (d doubles;
/// zero when R = 0).
inline VmfStats vmf_fit(const float *gradients, std::uint32_t num_critics,
                        std::uint64_t n, std::uint32_t d, std::uint64_t i,
                        const float *weights, double *scratch,
                        double *mu_out = nullptr) {
  double *xbar = scratch;       // d: mean resultant vector
  double *g_drv = scratch + d;  // d: sum_k w_k g_k, then its unit vector x
  for (std::uint32_t c = 0; c < d; ++c) xbar[c] = g_drv[c] = 0.0;
  for (std::uint32_t k = 0; k < num_critics; ++k) {
    const float *g = gradients + (static_cast<std::uint64_t>(k) * n + i) * d;
    double norm2 = 0.0;
    for (std::uint32_t c = 0; c < d; ++c)
      norm2 += static_cast<double>(g[c]) * g[c];
    const double inv = 1.0 / (std::sqrt(norm2) + kDirectionEps);
    for (std::uint32_t c = 0; c < d; ++c) xbar[c] += g[c] * inv;  // x_k
    const double w = weights ? static_cast<double>(weights[k]) : k == 0;
    if (w != 0.0)  // a zero weight adds nothing (and no 0 * inf)
      for (std::uint32_t c = 0; c < d; ++c) g_drv[c] += w * g[c];
  }
  double norm2 = 0.0;
  for (std::uint32_t c = 0; c < d; ++c) norm2 += g_drv[c] * g_drv[c];
  const double inv = 1.0 / (std::sqrt(norm2) + kDirectionEps);
  double *x_drv = g_drv;
  for (std::uint32_t c = 0; c < d; ++c) x_drv[c] = g_drv[c] * inv;
  const double inv_k = 1.0 / num_critics;
  double r2 = 0.0, dot = 0.0;
  for (std::uint32_t c = 0; c < d; ++c) {
    xbar[c] *= inv_k;
    r2 += xbar[c] * xbar[c];
    dot += xbar[c] * x_drv[c];  // xbar . x = R mu . x
  }
  VmfStats s;
  s.r = std::sqrt(r2);
  if (s.r > 1.0) s.r = 1.0;  // rounding of nearly identical directions
  s.kappa = vmf_kappa(s.r, d);
  s.priority = std::exp(dot);
  if (mu_out) {
    const double inv_r = s.r > 0.0 ? 1.0 / s.r : 0.0;
    for (std::uint32_t c = 0; c < d; ++c) mu_out[c] = xbar[c] * inv_r;
  }
  return s;
}

}  // namespace vmfer::sdk::replay
