// vmfer/sdk/nn/adam.hpp -- the Adam optimiser (Kingma and Ba 2015) over a
// plain parameter array, in PyTorch's formulation:
//
//   t   <- t + 1
//   m   <- beta1 m + (1 - beta1) g
//   v   <- beta2 v + (1 - beta2) g^2
//   p   <- p - (lr / (1 - beta1^t)) * m / (sqrt(v) / sqrt(1 - beta2^t) + eps)
//
// The moments are allocated once at construction; step() allocates nothing.
// Every entry is updated on its own, so step(.., workers) may split the
// entries in ranges over threads (workers.hpp) with the same bits.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "../error.hpp"
#include "../state.hpp"
#include "kernels.hpp"
#include "workers.hpp"

namespace vmfer::sdk::nn {

struct AdamConfig {
  float lr = 3e-4f;      ///< learning rate
  float beta1 = 0.9f;    ///< decay of the first moment
  float beta2 = 0.999f;  ///< decay of the second moment
  float eps = 1e-8f;     ///< added to the denominator
};

class Adam {
 public:
  Adam() = default;
  Adam(std::size_t num_params, AdamConfig config)
      : config_(config), m_(num_params, 0.0f), v_(num_params, 0.0f) {}

  /// Entries per thread below which a step is not split.
  static constexpr std::size_t kMinSplitParams = 16384;

  /// One step on params (size()) with gradient grads (size()). With workers
  /// (nullptr: on the calling thread only) the entries are split in ranges
  /// over its threads, each thread updating its range of params, m and v.
  void step(float *params, const float *grads, Workers *workers = nullptr) {
    ++t_;
    const double bc1 = 1.0 - std::pow(double(config_.beta1), double(t_));
    const double bc2 = 1.0 - std::pow(double(config_.beta2), double(t_));
    const float step_size = float(config_.lr / bc1);
    const float inv_sqrt_bc2 = float(1.0 / std::sqrt(bc2));
    split(workers, m_.size(), kMinSplitParams,
          [&](std::size_t begin, std::size_t end) {
            update(params, grads, begin, end, step_size, inv_sqrt_bc2);
          });
  }

  std::size_t size() const { return m_.size(); }
  std::uint64_t steps() const { return t_; }
  const AdamConfig &config() const { return config_; }
  const std::vector<float> &first_moment() const { return m_; }
  const std::vector<float> &second_moment() const { return v_; }

  void save(StateWriter &w) const {
    w.value(t_);
    w.vector(m_);
    w.vector(v_);
  }
  void load(StateReader &r) {
    r.value(t_);
    r.vector(m_, std::int64_t(m_.size()));
    r.vector(v_, std::int64_t(v_.size()));
  }

 private:
  // The step of the entries [begin, end) (kernels.hpp).
  void update(float *params, const float *grads, std::size_t begin,
              std::size_t end, float step_size, float inv_sqrt_bc2) {
    const float b1 = config_.beta1, b2 = config_.beta2;
    const kernels::AdamStep step{b1,          b2,        1.0f - b1,   1.0f - b2,
                                 config_.eps, step_size, inv_sqrt_bc2};
    kernels::adam(params + begin, grads + begin, m_.data() + begin,
                  v_.data() + begin, end - begin, step);
  }

  AdamConfig config_;
  std::uint64_t t_ = 0;
  std::vector<float> m_, v_;
};

}  // namespace vmfer::sdk::nn
