// lower-mean: Soft Actor-Critic (Haarnoja et al., "Soft Actor-Critic
// Algorithms and Applications", arXiv 1812.05905, 2018) over K critics whose
// policy maximises, per sample, the mean of its L lowest critics:
//
//   Q_pi(s_i, a_i) = (1/L) sum_{k in S_i} Q_k(s_i, a_i),
//   S_i = the L critics of lowest Q_k(s_i, a_i) (ties by the lower k)
//   actor loss:  L_pi = (1/n) sum_i [alpha log pi(a_i|s_i) - Q_pi(s_i, a_i)]
//
// L = 1 is SAC's min over the critics, L = K REDQ's mean (Chen et al. 2021);
// in between it is a trimmed mean, a combination of this project's. The
// feedback for samplers reports actor weights w_ik = 1/L for k in S_i and 0
// elsewhere, and dL_pi/da_i = -(1/(n L)) sum_{k in S_i} g_k(s_i), g_k =
// dQ_k/da at a_i. The soft target, the critic and temperature steps and the
// actor step around Q_pi are the SDK's (vmfer/sdk/nn/soft_actor_critic.hpp).
//
// The plugin is made of two source files that both use the networks:
// lower_mean.cpp (the parameters, the setup and the library's entry) and
// actor.cpp (the actor's reduction of the critics). A header-only SDK links
// such a plugin as it links one of a single file.
#pragma once

#include <vmfer/sdk/nn/nn.hpp>
#include <vmfer/sdk/nn/soft_actor_critic.hpp>
#include <vmfer/sdk/vmfer.hpp>

#include <cstdint>
#include <vector>

class LowerMean final : public vmfer::sdk::nn::SoftActorCritic {
 public:
  /// SAC's parameters (sdk::nn::SoftActorCriticConfig) with K = 5 critics,
  /// and L.
  struct Config : vmfer::sdk::nn::SoftActorCriticConfig {
    Config() { num_critics = 5; }
    int lowest = 2;  ///< L, critics in the mean of each sample (1 .. K)
    void read(const vmfer::sdk::Params &p);
  };

  static vmfer::sdk::Descriptor descriptor();
  explicit LowerMean(const vmfer::sdk::AlgorithmContext &ctx);

  // One actor update after every critic update, as SAC.
  bool actor_update_due() override { return critic_updates() > 0; }

 private:
  LowerMean(const vmfer_algorithm_setup_t &setup, const Config &config,
            vmfer::sdk::Host host);

  void actor_q(int n, float *q_pi, float *weights_out) override;
  void actor_q_gradient(int n, const float *grads, float *dl_da) override;

  int lowest_;
  std::vector<uint32_t> order_;   // K: the critics of one sample, by value
  std::vector<uint32_t> chosen_;  // L x max_batch: S_i, sample-major
};
