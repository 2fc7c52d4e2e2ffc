// redq: Randomized Ensembled Double Q-learning (Chen, Wang, Zhou and Ross,
// "Randomized Ensembled Double Q-Learning: Learning Fast Without a Model",
// ICLR 2021), on top of SAC with automatic entropy tuning (Haarnoja et al.
// 2018): an ensemble of K critics (the paper's N), a target from a random
// subset of M of them, and G critic updates per environment step
// (update-to-data ratio).
//
// The policy is a tanh-squashed Gaussian (vmfer/sdk/nn/squashed_gaussian.hpp):
// a = center + scale .* tanh(m(s) + sigma(s) .* eps), eps ~ N(0, I).
// Each of the G critic steps per environment step, on a critic batch:
//
//   in-target minimisation:  M indices S drawn uniformly from {1..K},
//                            a' ~ pi(.|s'),
//                            y = r + gamma (1 - d) (min_{k in S} Q'_k(s', a')
//                                                   - alpha log pi(a'|s'))
//   critic loss:             L_Q = sum_k (1/n) sum_i w_i (Q_k(s_i,a_i) - y_i)^2
//   targets:                 theta'_k <- (1 - tau) theta'_k + tau theta_k
//
// and once per G critic steps (actor_update_due) on the actor batch:
//
//   actor loss:              L_pi = (1/n) sum_i [alpha log pi(a_i|s_i)
//                                      - (1/K) sum_k Q_k(s_i, a_i)]
//   temperature:             L_alpha = -(1/n) sum_i log_alpha
//                                      (log pi(a_i|s_i) + Hbar), Hbar = -|A|
//
// The actor loss uses the mean over all K critics, so the feedback for
// samplers reports actor weights w_ik = 1/K for every sample: the direction
// that moves the actor is that of the mean gradient. The K gradients
// g_k = dQ_k/da at a_i come from one backward pass per critic for the whole
// batch, and dL_pi/da_i = -(1/(n K)) sum_k g_k(s_i).
//
// The soft target, the critic and temperature steps and the actor step
// around the mean are SAC's (vmfer/sdk/nn/soft_actor_critic.hpp, shared with
// sac); this file holds what REDQ changes: its defaults (K, M), G and the
// mean.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>

#include <vmfer/sdk/nn/nn.hpp>
#include <vmfer/sdk/nn/soft_actor_critic.hpp>
#include <vmfer/sdk/vmfer.hpp>

namespace vmfer::plugins {

class Redq final : public sdk::nn::SoftActorCritic {
 public:
  /// Hyperparameters, with the paper's defaults: K = 10 critics, M = 2 in
  /// the target min, G = 20; the rest as SAC's
  /// (sdk::nn::SoftActorCriticConfig).
  struct Config : sdk::nn::SoftActorCriticConfig {
    Config() {
      num_critics = 10;   // K, ensemble size (>= 2)
      target_subset = 2;  // M critics in the target min; 0 = all
    }
    int update_ratio = 20;  ///< G, critic updates per env step
    void read(const sdk::Params &p) {
      SoftActorCriticConfig::read(p);
      update_ratio = int(p.integer("update_ratio"));
    }
  };

  static sdk::Descriptor descriptor() {
    const Config d;
    sdk::nn::OwnParams own;
    own.after_ensemble = {sdk::integer("update_ratio", d.update_ratio,
                                       "G, critic updates per environment "
                                       "step (one actor update per G)")
                              .range(1, 1000)};
    return describe(
        "redq", "REDQ",
        "Randomized Ensembled Double Q-learning (Chen et al. 2021) on SAC: "
        "K critics, target min over a random subset of M, G critic "
        "updates per environment step, actor on the mean of all K. "
        "Offers per-critic action gradients (vMFER).",
        d.schema(own));
  }

  explicit Redq(const sdk::AlgorithmContext &ctx)
      : Redq(ctx.setup, read_config<Config>(ctx.params), ctx.host) {}

  Redq(const vmfer_algorithm_setup_t &setup, const Config &config,
       sdk::Host host)
      : SoftActorCritic("redq", setup, config, host),
        update_ratio_(config.update_ratio) {
    sdk::require(update_ratio_ >= 1, "redq: update_ratio must be >= 1");
  }

  /// G critic updates per environment step.
  vmfer_algorithm_info_t info() const override {
    return {uint32_t(num_critics()), uint32_t(update_ratio_)};
  }

  // One actor update per G critic updates (per environment step).
  bool actor_update_due() override {
    return critic_updates() > 0 && critic_updates() % update_ratio_ == 0;
  }

 private:
  // Qbar_i = (1/K) sum_k Q_k(s_i, a_i)
  void actor_q(int n, float *q_pi, float *weights_out) override {
    const int K = num_critics();
    std::fill(q_pi, q_pi + n, 0.0f);
    const float inv_k = 1.0f / float(K);
    for (int k = 0; k < K; ++k) {
      const float *q = critics_.value(k);
      for (int i = 0; i < n; ++i) q_pi[i] += inv_k * q[i];
    }
    // w_ik = 1/K: every critic enters the mean with the same weight.
    if (weights_out)
      std::fill(weights_out, weights_out + std::size_t(n) * K, inv_k);
  }

  // dL_pi/da_i = -(1/(n K)) sum_k g_k(s_i)
  void actor_q_gradient(int n, const float *grads, float *dl_da) override {
    const int K = num_critics();
    const std::size_t per_critic = std::size_t(n) * act_dim_;
    const float inv_n = 1.0f / float(n), inv_k = 1.0f / float(K);
    const float c = -inv_n * inv_k;
    for (std::size_t at = 0; at < per_critic; ++at) dl_da[at] = c * grads[at];
    for (int k = 1; k < K; ++k) {
      const float *g = grads + k * per_critic;
      for (std::size_t at = 0; at < per_critic; ++at) dl_da[at] += c * g[at];
    }
  }

  int update_ratio_;
};

}  // namespace vmfer::plugins
