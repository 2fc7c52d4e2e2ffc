// td3: Twin Delayed Deep Deterministic policy gradient (Fujimoto, van Hoof
// and Meger, "Addressing Function Approximation Error in Actor-Critic
// Methods", ICML 2018), with an ensemble of K >= 2 critics.
//
// One gradient step on a critic batch of n transitions (s, a, r, s', d):
//
//   target policy smoothing:  a' = clip(mu'(s') + clip(sigma eps, -c, c)
//                                       .* scale, low, high),  eps ~ N(0, I)
//   clipped double Q target:  y = r + gamma (1 - d) min_{k in S} Q'_k(s', a')
//                             S = all K critics, or a random subset of M
//   critic loss:              L_Q = sum_k (1/n) sum_i w_i (Q_k(s_i,a_i) -
//   y_i)^2
//
// and, every policy_delay critic steps, on the actor batch:
//
//   actor loss (DPG):         L_mu = -(1/n) sum_i Q_1(s_i, mu(s_i))
//   target networks:          theta' <- (1 - tau) theta' + tau theta
//
// mu(s) = center + scale .* tanh(f(s)), with the action box [low, high]
// mapped by center = (high + low)/2, scale = (high - low)/2. Q_1 alone
// drives the actor loss, so the feedback for samplers reports actor weights
// w_i = e_1 for every sample; its K gradients g_k = dQ_k/da at a = mu(s)
// come from one backward pass per critic for the whole batch (the pass of
// Q_1 also gives the actor loss gradient).
//
// The plumbing (checks, feedback and critic values for samplers, the state
// blob, the ensemble's parameters) and the target min and critic fit that
// TD3 shares with sac and redq are vmfer/sdk/nn/actor_critic.hpp's.
//
// With several compute threads the critics run side by side, and the passes
// that run alone (the actor's and the target actor's forward passes, critic
// 1's passes in the plain actor step, the actor's backward pass, its Adam
// and Polyak steps) are split over the threads (workers(), the same bits as
// one thread).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <string>
#include <vector>

#include <vmfer/sdk/nn/actor_critic.hpp>
#include <vmfer/sdk/nn/nn.hpp>
#include <vmfer/sdk/vmfer.hpp>

namespace vmfer::plugins {

class Td3 final : public sdk::nn::ActorCritic {
 public:
  /// Hyperparameters, with the paper's defaults: K = 2 critics, all in the
  /// target min, 256-256 networks, Adam at 3e-4, gamma 0.99, tau 0.005
  /// (sdk::nn::ActorCriticConfig), target smoothing 0.2 clipped at 0.5,
  /// behaviour noise 0.1 and a policy delay of 2
  /// (sdk::nn::DeterministicActorConfig).
  struct Config : sdk::nn::ActorCriticConfig,
                  sdk::nn::DeterministicActorConfig {
    void read(const sdk::Params &p) {
      ActorCriticConfig::read(p);
      read_deterministic(p);
    }
  };

  static sdk::Descriptor descriptor() {
    const Config d;
    return describe(
        "td3", "TD3",
        "Twin Delayed DDPG (Fujimoto et al. 2018) with an ensemble of K "
        "critics; the target is the min over all K or over a random "
        "subset of M. Offers per-critic action gradients (vMFER).",
        d.schema({{}, {}, d.deterministic_schema()}));
  }

  explicit Td3(const sdk::AlgorithmContext &ctx)
      : Td3(ctx.setup, read_config<Config>(ctx.params), ctx.host) {}

  Td3(const vmfer_algorithm_setup_t &setup, const Config &config,
      sdk::Host host)
      : ActorCritic("td3", setup, config, host), cfg_(config) {
    sdk::require(cfg_.policy_delay >= 1, "td3: policy_delay must be >= 1");
    actor_ = sdk::nn::Mlp(sdk::nn::layer_sizes(obs_dim_, hidden(), act_dim_),
                          max_batch_, rng_);
    actor_target_ = actor_;
    actor_opt_ = sdk::nn::Adam(actor_.num_params(), {float(cfg_.actor_lr)});
    make_critics();
    head_ = sdk::nn::TanhBox(act_dim_, max_batch_, scale_, center_);
    head_grad_.assign(std::size_t(act_dim_) * max_batch_, 0.0f);
  }

  bool actor_update_due() override {
    return critic_updates() > 0 && critic_updates() % cfg_.policy_delay == 0;
  }

  sdk::nn::Mlp &actor() { return actor_; }

 private:
  // Behaviour policy: mu(s) + N(0, (exploration_noise * scale)^2), clipped
  // to the box; evaluation policy: mu(s).
  void act_batch(const float *obs, int n, bool deterministic,
                 float *action_out) override {
    policy(obs, n, actor_, action_out, false);
    if (deterministic) return;
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < act_dim_; ++j) {
        float &a = action_out[std::size_t(i) * act_dim_ + j];
        a += float(cfg_.exploration_noise * scale_[j] * rng_.normal());
        a = std::clamp(a, low_[j], high_[j]);
      }
  }

  void critic_step(const vmfer_batch_t &b, float *td_error_out) override {
    const int n = int(b.size);
    // a' = clip(mu'(s') + clip(sigma eps, -c, c) .* scale, low, high)
    float *next_action = action_.data();
    policy(b.next_obs, n, actor_target_, next_action, false);
    const float sigma = float(cfg_.policy_noise), clip = float(cfg_.noise_clip);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < act_dim_; ++j) {
        float &a = next_action[std::size_t(i) * act_dim_ + j];
        const float noise =
            std::clamp(float(sigma * rng_.normal()), -clip, clip);
        a = std::clamp(a + noise * scale_[j], low_[j], high_[j]);
      }
    // y = r + gamma (1 - d) min_{k in S} Q'_k(s', a')
    min_target(b.next_obs, next_action, n, target_q_.data());
    const float gamma = float(cfg_.discount);
    for (int i = 0; i < n; ++i)
      y_[i] = b.reward[i] + gamma * (1.0f - b.terminated[i]) * target_q_[i];
    // L_Q = sum_k (1/n) sum_i w_i (Q_k(s_i, a_i) - y_i)^2, one Adam step each.
    fit_critics(b, y_.data(), td_error_out);
  }

  // gradients_out: K x n x A (critic-major), or nullptr (then only Q_1 is
  // evaluated, all the plain actor update needs).
  void actor_step(const vmfer_batch_t &b, float *gradients_out,
                  float *weights_out, bool train) override {
    const int n = int(b.size);
    // a_i = mu(s_i), keeping tanh(f(s_i)) for the backward pass.
    policy(b.obs, n, actor_, action_.data(), true);
    // g_k = dQ_k/da at a = mu(s): one backward pass per critic.
    const int K = num_critics();
    const float *grads =
        critic_gradients(b.obs, n, gradients_out ? K : 1, gradients_out);
    if (weights_out) {  // w_i = e_1: L_mu involves Q_1 only
      std::fill(weights_out, weights_out + std::size_t(n) * K, 0.0f);
      for (int i = 0; i < n; ++i) weights_out[std::size_t(i) * K] = 1.0f;
    }
    // L_mu = -(1/n) sum_i Q_1(s_i, mu(s_i))
    const float *q1 = critics_.value(0);
    double loss = 0;
    for (int i = 0; i < n; ++i) loss -= q1[i];
    loss /= n;
    check_loss(loss, "actor");
    if (!train) return;
    // dL_mu/dz = -(1/n) g_1 .* scale .* (1 - tanh(z)^2), z = the actor output
    const float inv_n = 1.0f / float(n);
    for (std::size_t at = 0; at < std::size_t(n) * act_dim_; ++at)
      head_grad_[at] = -inv_n * grads[at];  // dL_mu/da, from Q_1
    head_.backward(head_grad_.data(), n, head_grad_.data());
    actor_.backward(n, head_grad_.data(), /*param_grads=*/true, nullptr, 0,
                    workers());
    actor_opt_.step(actor_.params(), actor_.grads(), workers());
    // theta' <- (1 - tau) theta' + tau theta, for the actor and every critic.
    const float tau = float(cfg_.tau);
    actor_target_.soft_update_from(actor_, tau, workers());
    critics_.soft_update(tau);
    count_actor_update(loss);
  }

  void state(sdk::nn::StateParts &parts) override {
    parts(actor_, actor_target_, actor_opt_, critics_);
  }

  // a = center + scale .* tanh(net(obs)) for n <= max_batch columns (the
  // head, sdk/nn/tanh_box.hpp); keep = true keeps tanh(net(obs)) for the
  // head's backward pass. The network's pass is split over the threads.
  void policy(const float *obs, int n, sdk::nn::Mlp &net, float *action_out,
              bool keep) {
    std::memcpy(net.input(), obs, sizeof(float) * std::size_t(n) * obs_dim_);
    net.forward(n, workers());
    if (keep)
      head_.forward(net.output(), n, action_out);
    else
      head_.apply(net.output(), n, action_out);
  }

  Config cfg_;
  sdk::nn::Mlp actor_, actor_target_;
  sdk::nn::Adam actor_opt_;
  sdk::nn::TanhBox head_;         // a = center + scale .* tanh(z)
  std::vector<float> head_grad_;  // max_batch x A: dL/da, then dL/dz
};

}  // namespace vmfer::plugins
