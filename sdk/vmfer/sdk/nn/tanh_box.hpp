// vmfer/sdk/nn/tanh_box.hpp -- the deterministic policy head of TD3 and
// DDPG-like algorithms: a network output z squashed into the action box.
//
// For n outputs z (n x A) and the box [low, high]:
//
//   a = center + scale .* tanh(z),   center = (high + low)/2,
//                                    scale = (high - low)/2
//
// and, given dL/da (n x A), the backward pass through the head:
//
//   dL/dz = dL/da .* scale .* (1 - tanh(z)^2)
//
// forward() keeps tanh(z) for backward(); apply() is forward() without
// keeping anything (target networks, act()). Buffers are sized at
// construction from max_batch; nothing allocates afterwards.
#pragma once

#include <cmath>
#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include "../error.hpp"

namespace vmfer::sdk::nn {

class TanhBox {
 public:
  TanhBox() = default;
  /// scale and center: action_dim entries each, scale > 0 (as
  /// SquashedGaussian's).
  TanhBox(int action_dim, int max_batch, std::vector<float> scale,
          std::vector<float> center)
      : a_(action_dim),
        max_batch_(max_batch),
        scale_(std::move(scale)),
        center_(std::move(center)),
        t_(std::size_t(action_dim) * max_batch, 0.0f) {
    require(a_ >= 1 && max_batch_ >= 1,
            "TanhBox: action_dim and max_batch must be >= 1");
    require(scale_.size() == std::size_t(a_) && center_.size() == scale_.size(),
            "TanhBox: scale and center need action_dim entries each");
    for (int j = 0; j < a_; ++j)
      require(std::isfinite(scale_[j]) && std::isfinite(center_[j]) &&
                  scale_[j] > 0.0f,
              "TanhBox: scale must be finite and > 0, center finite");
  }

  /// The head of the box [low, high] (action_dim entries each, finite,
  /// low < high), e.g. a setup's action_low and action_high.
  static TanhBox for_box(const float *low, const float *high, int action_dim,
                         int max_batch) {
    require(low != nullptr && high != nullptr, "TanhBox: action box is NULL");
    std::vector<float> scale, center;
    for (int j = 0; j < action_dim; ++j) {
      require(
          std::isfinite(low[j]) && std::isfinite(high[j]) && low[j] < high[j],
          "TanhBox: the action box must be finite with low < high "
          "(dimension " +
              std::to_string(j) + ")");
      center.push_back(0.5f * (high[j] + low[j]));
      scale.push_back(0.5f * (high[j] - low[j]));
    }
    return TanhBox(action_dim, max_batch, std::move(scale), std::move(center));
  }

  int action_dim() const { return a_; }
  const std::vector<float> &scale() const { return scale_; }
  const std::vector<float> &center() const { return center_; }

  /// a = center + scale .* tanh(z) for n <= max_batch samples; keeps tanh(z)
  /// for backward().
  void forward(const float *z, int n, float *action_out) {
    check_n(n);
    map(z, n, action_out, t_.data());
  }

  /// forward() that keeps nothing.
  void apply(const float *z, int n, float *action_out) const {
    map(z, n, action_out, nullptr);
  }

  /// tanh(z) of the last forward(): n x A.
  const float *last_tanh() const { return t_.data(); }

  /// dL/dz = dL/da .* scale .* (1 - tanh(z)^2) for the n samples of the last
  /// forward(z, n). dl_dz may alias dl_da.
  void backward(const float *dl_da, int n, float *dl_dz) const {
    check_n(n);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < a_; ++j) {
        const std::size_t at = std::size_t(i) * a_ + j;
        const float t = t_[at];
        dl_dz[at] = dl_da[at] * scale_[j] * (1.0f - t * t);
      }
  }

 private:
  void map(const float *z, int n, float *action_out, float *t_out) const {
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < a_; ++j) {
        const std::size_t at = std::size_t(i) * a_ + j;
        const float t = std::tanh(z[at]);
        if (t_out) t_out[at] = t;
        action_out[at] = center_[j] + scale_[j] * t;
      }
  }

  void check_n(int n) const {
    if (n < 1 || n > max_batch_)
      throw InvalidArgument("TanhBox: batch of " + std::to_string(n) +
                            " columns, expected 1.." +
                            std::to_string(max_batch_));
  }

  int a_ = 0, max_batch_ = 0;
  std::vector<float> scale_, center_;
  std::vector<float> t_;  // tanh(z) of the last forward: max_batch x A
};

}  // namespace vmfer::sdk::nn
