// kinked: a valid algorithm (a fixed deterministic actor, no learning) with
// two critics whose values have two kinks close around the actor's action,
// for the gradient check of `vmfer check`. Critic k is
//
//   Q_k(s, a) = sum_j c_kj a_j
//               + S [relu(a_0 - pi_0(s) - e) - relu(pi_0(s) - a_0 - e)]
//
// where the bracket is there only for observations with s_0 > 0.9 (two of
// the 16 samples of the checker's batch, so 4 of its 64 gradient entries).
// Its gradient at the actor's action pi(s) is c_k, which the algorithm
// reports. With e = 0.6e-3 both kinks lie within a step h = 1e-3 of pi_0(s),
// one on each side: the forward and the backward quotients of Q_k at h agree,
// both c_k0 + 0.4 S, and differ from the gradient; at a step below e they are
// c_k0. One flaw, chosen by a KINKED_* definition:
//   KINKED_SWAPPED     reports the gradients of the other critic (c_1 for
//                      critic 0, c_0 for critic 1)
//   KINKED_EVERYWHERE  has the kinks for every observation: correct
//                      gradients, but half of the entries need a recheck
// Without a flaw the library passes every check. ALG_ID names the plugin.
#include <vmfer/sdk/vmfer.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#ifndef ALG_ID
#define ALG_ID "kinked"
#endif

namespace {

using namespace vmfer::sdk;

constexpr uint32_t kCritics = 2;
constexpr double kSlope = 100.0;  // S
constexpr double kGap = 0.6e-3;   // e
#ifdef KINKED_EVERYWHERE
constexpr double kKinkedAt = -1e30;  // the bug: kinks for every observation
#else
constexpr double kKinkedAt = 0.9;  // the kinks are there when s_0 > this
#endif

double relu(double x) { return x > 0 ? x : 0.0; }

class Kinked final : public Algorithm {
 public:
  static Descriptor descriptor() {
    return {ALG_ID,
            "Kinked test algorithm",
            "1.0.0",
            "A fixed deterministic actor and two critics, linear in the "
            "action but for two kinks close around the actor's action; a "
            "test double of vmfer check.",
            {},
            {VMFER_EXT_ALGORITHM_FEEDBACK, VMFER_EXT_ALGORITHM_CRITIC_VALUES,
             VMFER_FEEDBACK_ACTION_GRADIENTS, VMFER_FEEDBACK_ACTOR_ACTIONS,
             VMFER_FEEDBACK_ACTOR_WEIGHTS},
            {}};
  }
  explicit Kinked(const AlgorithmContext &ctx)
      : low_(ctx.setup.action_low, ctx.setup.action_low + ctx.setup.action_dim),
        high_(ctx.setup.action_high,
              ctx.setup.action_high + ctx.setup.action_dim),
        obs_dim_(ctx.setup.obs_dim),
        actions_(std::size_t(ctx.setup.max_batch_size) * ctx.setup.action_dim) {
  }
  vmfer_algorithm_info_t info() const override { return {kCritics, 1}; }
  void act(uint32_t n, const float *obs, bool, float *action) override {
    require_finite(obs, std::size_t(n) * obs_dim_, "act: obs");
    for (uint32_t i = 0; i < n; ++i)
      policy(obs + std::size_t(i) * obs_dim_, action + std::size_t(i) * dim());
  }
  void update_critic(const vmfer_batch_t &b, float *td) override {
    const std::size_t n = b.size;
    require_finite(b.obs, n * b.obs_dim, "batch obs");
    require_finite(b.action, n * b.action_dim, "batch action");
    require_finite(b.reward, n, "batch reward");
    require_finite(b.next_obs, n * b.obs_dim, "batch next_obs");
    require_finite(b.terminated, n, "batch terminated");
    if (b.weight) require_finite(b.weight, n, "batch weight");
    if (td) std::fill(td, td + n, 0.0f);
    ++updates_;
  }
  bool actor_update_due() override { return true; }
  void update_actor(const vmfer_batch_t &b) override {
    require_finite(b.obs, std::size_t(b.size) * b.obs_dim, "batch obs");
  }
  bool has_action_gradients() const override { return true; }
  void action_gradients(const vmfer_batch_t &b, float *gradients,
                        float *weights) override {
    require_finite(b.obs, std::size_t(b.size) * b.obs_dim, "batch obs");
    const std::size_t n = b.size, d = dim();
    act(b.size, b.obs, true, actions_.data());
    for (uint32_t k = 0; k < kCritics; ++k) {
#ifdef KINKED_SWAPPED
      const uint32_t reported = kCritics - 1 - k;  // the bug
#else
      const uint32_t reported = k;
#endif
      for (std::size_t i = 0; i < n; ++i)
        for (std::size_t j = 0; j < d; ++j)
          gradients[(k * n + i) * d + j] = float(slope(reported, j));
    }
    std::fill(weights, weights + n * kCritics, 1.0f / float(kCritics));
  }
  void update_actor_with_gradients(const vmfer_batch_t &b, float *gradients,
                                   float *weights) override {
    action_gradients(b, gradients, weights);
    update_actor(b);
  }
  const float *actor_actions() const override { return actions_.data(); }
  bool has_critic_values() const override { return true; }
  void critic_values(uint32_t n, const float *obs, const float *act,
                     float *q) override {
    const std::size_t d = dim();
    std::vector<float> pi(d);
    for (uint32_t i = 0; i < n; ++i) {
      const float *s = obs + std::size_t(i) * obs_dim_;
      const float *a = act + std::size_t(i) * d;
      policy(s, pi.data());
      // The kinks, at pi_0(s) - e and pi_0(s) + e.
      const double x = double(a[0]) - double(pi[0]);
      const double kinks =
          s[0] > kKinkedAt ? kSlope * (relu(x - kGap) - relu(-x - kGap)) : 0.0;
      for (uint32_t k = 0; k < kCritics; ++k) {
        double v = kinks;
        for (std::size_t j = 0; j < d; ++j) v += slope(k, j) * double(a[j]);
        q[std::size_t(k) * n + i] = float(v);
      }
    }
  }
  void save(StateWriter &w) const override {
    w.begin("kinked", 1);
    w.value(updates_);
  }
  void load(StateReader &r) override {
    r.expect("kinked", 1);
    updates_ = r.value<uint64_t>();
  }

 private:
  std::size_t dim() const { return low_.size(); }
  /// c_kj, the gradient of critic k in action coordinate j.
  static double slope(uint32_t k, std::size_t j) {
    return (k == 0 ? 0.5 : -0.75) + 0.125 * double(j);
  }
  /// pi(s): a smooth function of the observation, inside the box.
  void policy(const float *s, float *a) const {
    for (std::size_t j = 0; j < dim(); ++j) {
      const double mid = 0.5 * (double(low_[j]) + high_[j]),
                   half = 0.5 * (double(high_[j]) - low_[j]);
      a[j] = float(mid +
                   0.5 * half * std::sin(double(s[j % obs_dim_]) + double(j)));
    }
  }

  std::vector<float> low_, high_;
  uint32_t obs_dim_;
  std::vector<float> actions_;  // the actions of the last gradients
  uint64_t updates_ = 0;
};

}  // namespace

VMFER_PLUGIN_LIBRARY(Kinked)
