// vmfer/sdk/nn/soft_actor_critic.hpp -- Soft Actor-Critic with automatic
// entropy tuning (Haarnoja et al., "Soft Actor-Critic Algorithms and
// Applications", arXiv 1812.05905, 2018) over an ensemble of K critics: the
// steps that sac and redq (plugins/algorithms/) share. What differs between
// them stays in their own files: the defaults, the schedule
// (actor_update_due(), info()) and the critics' value that the actor
// maximises (actor_q() and actor_q_gradient(): the min for SAC, the mean
// for REDQ).
//
// The policy is a tanh-squashed Gaussian (squashed_gaussian.hpp):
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
// and, when the algorithm's schedule says so, on the actor batch (a_i the
// reparameterised sample of the loss):
//
//   actor loss:    L_pi = (1/n) sum_i [alpha log pi(a_i|s_i) - Q_pi(s_i, a_i)]
//                  Q_pi = sum_k w_ik Q_k, the algorithm's reduction of the K
//                  critics (actor_q), with gradient dL_pi/da_i =
//                  -(1/n) sum_k w_ik g_k(s_i) (actor_q_gradient)
//   temperature:   L_alpha = -(1/n) sum_i log_alpha (log pi(a_i|s_i) + Hbar),
//                  Hbar = -|A| (target entropy), Adam on log_alpha
//
// The K gradients g_k = dQ_k/da at a_i come from one backward pass per
// critic for the whole batch; they are the feedback for samplers, with the
// weights w_ik of actor_q().
//
// With several compute threads the critics run side by side and the policy
// network's passes (forward, backward, Adam step) are split over the threads
// (workers(), the same bits as one thread); the head, its random draws and
// the sums over samples (losses, log-probabilities) stay on the calling
// thread, in order.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstring>
#include <string>
#include <vector>

#include <vmfer/sdk/error.hpp>
#include <vmfer/sdk/host.hpp>
#include <vmfer/sdk/params.hpp>

#include "actor_critic.hpp"
#include "adam.hpp"
#include "mlp.hpp"
#include "squashed_gaussian.hpp"

namespace vmfer::sdk::nn {

/// The hyperparameters of soft actor-critics: the ensemble's and the
/// temperature's, with SAC's defaults.
struct SoftActorCriticConfig : ActorCriticConfig {
  double alpha_lr = 3e-4;      ///< Adam learning rate of log alpha
  double initial_alpha = 1.0;  ///< temperature at the start
  bool autotune = true;        ///< tune alpha towards entropy -|A|

  /// The descriptor's parameters: ActorCriticConfig's, alpha_lr after the
  /// networks' and initial_alpha and autotune after tau, then the
  /// algorithm's own where own puts them (after those).
  std::vector<Param> schema(const Own &own = {}) const {
    Own all = own;
    all.after_networks.insert(
        all.after_networks.begin(),
        real("alpha_lr", alpha_lr, "Adam learning rate of log alpha")
            .at_least(0));
    all.last.insert(
        all.last.begin(),
        {real("initial_alpha", initial_alpha, "initial temperature alpha")
             .at_least(1e-8),
         boolean("autotune", autotune,
                 "tune alpha so that the entropy approaches -|A|")});
    return ActorCriticConfig::schema(all, "policy", "target critics");
  }

  void read(const Params &p) {
    ActorCriticConfig::read(p);
    alpha_lr = p.real("alpha_lr");
    initial_alpha = p.real("initial_alpha");
    autotune = p.boolean("autotune");
  }
};

class SoftActorCritic : public ActorCritic {
 public:
  float alpha() const { return std::exp(log_alpha_); }
  Mlp &actor() { return actor_; }

 protected:
  SoftActorCritic(std::string id, const vmfer_algorithm_setup_t &setup,
                  const SoftActorCriticConfig &config, Host host)
      : ActorCritic(id, setup, config, host), cfg_(config) {
    require(cfg_.initial_alpha > 0, id + ": initial_alpha must be > 0");
    // The policy network outputs [m; log sigma], 2A rows.
    actor_ =
        Mlp(layer_sizes(obs_dim_, hidden(), 2 * act_dim_), max_batch_, rng_);
    actor_opt_ = Adam(actor_.num_params(), {float(cfg_.actor_lr)});
    head_ = SquashedGaussian(act_dim_, max_batch_, scale_, center_);
    make_critics();
    log_alpha_ = float(std::log(cfg_.initial_alpha));
    alpha_opt_ = Adam(1, {float(cfg_.alpha_lr)});
    target_entropy_ = -float(act_dim_);
    const std::size_t an = std::size_t(act_dim_) * max_batch_;
    dl_da_.assign(an, 0.0f);
    head_grad_.assign(2 * an, 0.0f);
    logp_.assign(max_batch_, 0.0f);
    dl_dlogp_.assign(max_batch_, 0.0f);
  }

  /// Q_pi(s_i, a_i) of the actor loss from the K critics' values at the
  /// policy's actions (critics().value(k), n each) into q_pi (n), and, when
  /// weights_out is not nullptr, the weights w_ik with which each critic
  /// enters it (n x K, sample-major).
  virtual void actor_q(int n, float *q_pi, float *weights_out) = 0;
  /// dL_pi/da_i = -(1/n) dQ_pi/da_i into dl_da (n x A), from the K
  /// critics' gradients g_k (K x n x A, critic-major), after actor_q().
  virtual void actor_q_gradient(int n, const float *grads, float *dl_da) = 0;

 private:
  // Behaviour policy: a sample of pi(.|s); evaluation policy: the squashed
  // mean center + scale .* tanh(m(s)).
  void act_batch(const float *obs, int n, bool deterministic,
                 float *action_out) override {
    run_actor(obs, n);
    if (deterministic)
      head_.mean_action(actor_.output(), n, action_out);
    else
      head_.sample(actor_.output(), n, rng_, action_out, nullptr);
  }

  void critic_step(const vmfer_batch_t &b, float *td_error_out) override {
    const int n = int(b.size);
    // a' ~ pi(.|s') and log pi(a'|s')
    run_actor(b.next_obs, n);
    head_.sample(actor_.output(), n, rng_, action_.data(), logp_.data());
    // y = r + gamma (1 - d) (min_{k in S} Q'_k(s', a') - alpha log pi(a'|s'))
    min_target(b.next_obs, action_.data(), n, target_q_.data());
    const float gamma = float(cfg_.discount), alpha = std::exp(log_alpha_);
    for (int i = 0; i < n; ++i)
      y_[i] = b.reward[i] + gamma * (1.0f - b.terminated[i]) *
                                (target_q_[i] - alpha * logp_[i]);
    // L_Q = sum_k (1/n) sum_i w_i (Q_k(s_i, a_i) - y_i)^2
    fit_critics(b, y_.data(), td_error_out);
    // theta'_k <- (1 - tau) theta'_k + tau theta_k
    critics_.soft_update(float(cfg_.tau));
  }

  void actor_step(const vmfer_batch_t &b, float *gradients_out,
                  float *weights_out, bool train) override {
    const int n = int(b.size);
    // a_i = center + scale .* tanh(m + sigma .* eps_i), log pi(a_i|s_i)
    run_actor(b.obs, n);
    head_.sample(actor_.output(), n, rng_, action_.data(), logp_.data());
    // Q_k(s_i, a_i) and g_k = dQ_k/da: one forward and one backward per k.
    const float *grads =
        critic_gradients(b.obs, n, num_critics(), gradients_out);
    // Q_pi(s_i, a_i) = sum_k w_ik Q_k(s_i, a_i), the algorithm's reduction
    actor_q(n, target_q_.data(), weights_out);
    const float alpha = std::exp(log_alpha_);
    double loss = 0, mean_logp = 0;
    for (int i = 0; i < n; ++i) {
      loss += double(alpha) * logp_[i] - target_q_[i];
      mean_logp += logp_[i];
    }
    loss /= n;
    mean_logp /= n;
    check_loss(loss, "actor");
    if (!train) return;
    // dL_pi/da_i = -(1/n) sum_k w_ik g_k(s_i), dL_pi/dlog pi_i = alpha / n
    actor_q_gradient(n, grads, dl_da_.data());
    const float inv_n = 1.0f / float(n);
    for (int i = 0; i < n; ++i) dl_dlogp_[i] = alpha * inv_n;
    head_.backward(actor_.output(), n, dl_da_.data(), dl_dlogp_.data(),
                   head_grad_.data());
    actor_.backward(n, head_grad_.data(), /*param_grads=*/true, nullptr, 0,
                    workers());
    actor_opt_.step(actor_.params(), actor_.grads(), workers());
    // dL_alpha/dlog_alpha = -(1/n) sum_i (log pi_i + Hbar)
    if (cfg_.autotune) {
      const float grad = -float(mean_logp + target_entropy_);
      alpha_opt_.step(&log_alpha_, &grad);
    }
    count_actor_update(loss);
    host_.metric("alpha", std::exp(double(log_alpha_)));
    host_.metric("entropy", -mean_logp);
  }

  void state(StateParts &parts) override {
    parts(actor_, actor_opt_, critics_, log_alpha_, alpha_opt_);
  }

  void run_actor(const float *obs, int n) {
    std::memcpy(actor_.input(), obs, sizeof(float) * std::size_t(n) * obs_dim_);
    actor_.forward(n, workers());
  }

  SoftActorCriticConfig cfg_;
  Mlp actor_;
  Adam actor_opt_;
  SquashedGaussian head_;
  float log_alpha_ = 0.0f;
  Adam alpha_opt_;
  float target_entropy_ = 0.0f;
  // Scratch, sized once from max_batch.
  std::vector<float> dl_da_, head_grad_, logp_, dl_dlogp_;
};

}  // namespace vmfer::sdk::nn
