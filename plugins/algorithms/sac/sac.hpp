// sac: Soft Actor-Critic with automatic entropy tuning (Haarnoja et al.,
// "Soft Actor-Critic Algorithms and Applications", arXiv 1812.05905, 2018),
// with an ensemble of K >= 2 critics.
//
// The policy is a tanh-squashed Gaussian (vmfer/sdk/nn/squashed_gaussian.hpp):
// a = center + scale .* tanh(m(s) + sigma(s) .* eps), eps ~ N(0, I).
// One gradient step on a critic batch of n transitions (s, a, r, s', d):
//
//   soft target:   a' ~ pi(.|s'),
//                  y = r + gamma (1 - d) (min_{k in S} Q'_k(s', a')
//                                         - alpha log pi(a'|s'))
//                  S = all K critics, or a random subset of M
//   critic loss:   L_Q = sum_k (1/n) sum_i w_i (Q_k(s_i, a_i) - y_i)^2
//   targets:       theta'_k <- (1 - tau) theta'_k + tau theta_k (every step)
//
// and, after every critic step, on the actor batch (a_i the reparameterised
// sample of the loss):
//
//   actor loss:    L_pi = (1/n) sum_i [alpha log pi(a_i|s_i)
//                                      - min_k Q_k(s_i, a_i)]
//   temperature:   L_alpha = -(1/n) sum_i log_alpha (log pi(a_i|s_i) + Hbar),
//                  Hbar = -|A| (target entropy), Adam on log_alpha
//
// The critic attaining the minimum drives the actor loss for that sample, so
// the feedback for samplers reports actor weights w_i = e_{driver_i},
// driver_i = argmin_k Q_k(s_i, a_i); the K gradients g_k = dQ_k/da at a_i
// come from one backward pass per critic for the whole batch, and the
// actor's gradient dL_pi/da_i = -(1/n) g_{driver_i}(s_i) is assembled from
// them.
//
// The soft target, the critic and temperature steps and the actor step
// around the min are those of every soft actor-critic
// (vmfer/sdk/nn/soft_actor_critic.hpp, shared with redq); this file holds
// SAC's defaults, its schedule and the min.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <vmfer/sdk/nn/nn.hpp>
#include <vmfer/sdk/nn/soft_actor_critic.hpp>
#include <vmfer/sdk/vmfer.hpp>

namespace vmfer::plugins {

class Sac final : public sdk::nn::SoftActorCritic {
 public:
  /// Hyperparameters, with the paper's defaults: K = 2 critics, all in the
  /// target min, 256-256 networks, Adam at 3e-4, gamma 0.99, tau 0.005,
  /// alpha tuned from 1 (sdk::nn::SoftActorCriticConfig).
  struct Config : sdk::nn::SoftActorCriticConfig {};

  static sdk::Descriptor descriptor() {
    return describe(
        "sac", "SAC",
        "Soft Actor-Critic with automatic entropy tuning (Haarnoja et al. "
        "2018), tanh-squashed Gaussian policy, ensemble of K critics. "
        "Offers per-critic action gradients (vMFER).",
        Config().schema());
  }

  explicit Sac(const sdk::AlgorithmContext &ctx)
      : Sac(ctx.setup, read_config<Config>(ctx.params), ctx.host) {}

  Sac(const vmfer_algorithm_setup_t &setup, const Config &config,
      sdk::Host host)
      : SoftActorCritic("sac", setup, config, host) {
    driver_.assign(max_batch_, 0);
  }

  // One actor update after every critic update.
  bool actor_update_due() override { return critic_updates() > 0; }

 private:
  // driver_i = argmin_k Q_k(s_i, a_i); Q_pi = min_k Q_k
  void actor_q(int n, float *q_pi, float *weights_out) override {
    const int K = num_critics();
    std::fill(driver_.begin(), driver_.begin() + n, 0u);
    std::copy(critics_.value(0), critics_.value(0) + n, q_pi);
    for (int k = 1; k < K; ++k) {
      const float *q = critics_.value(k);
      for (int i = 0; i < n; ++i)
        if (q[i] < q_pi[i]) {
          q_pi[i] = q[i];
          driver_[i] = uint32_t(k);
        }
    }
    if (weights_out) {  // w_i = e_{driver_i}: the minimum enters L_pi
      std::fill(weights_out, weights_out + std::size_t(n) * K, 0.0f);
      for (int i = 0; i < n; ++i)
        weights_out[std::size_t(i) * K + driver_[i]] = 1.0f;
    }
  }

  // dL_pi/da_i = -(1/n) g_{driver_i}(s_i)
  void actor_q_gradient(int n, const float *grads, float *dl_da) override {
    const std::size_t per_critic = std::size_t(n) * act_dim_;
    const float inv_n = 1.0f / float(n);
    for (int i = 0; i < n; ++i) {
      const float *g =
          grads + driver_[i] * per_critic + std::size_t(i) * act_dim_;
      for (int j = 0; j < act_dim_; ++j)
        dl_da[std::size_t(i) * act_dim_ + j] = -inv_n * g[j];
    }
  }

  std::vector<uint32_t> driver_;  // max_batch
};

}  // namespace vmfer::plugins
