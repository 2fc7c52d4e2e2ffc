// ensemble-ddpg: a deterministic actor-critic (DDPG: Lillicrap et al.,
// "Continuous control with deep reinforcement learning", ICLR 2016) with an
// ensemble of K critics trained towards a lower confidence bound of their
// targets, and the actor trained on the ensemble mean.
//
// One gradient step on a critic batch of n transitions (s, a, r, s', d):
//
//   target action:   a' = clip(mu'(s') + clip(sigma eps, -c, c) .* scale,
//                          low, high),  eps ~ N(0, I)   (sigma = 0: DDPG's)
//   target values:   q_k = Q'_k(s', a'),  k = 1 .. K
//   pessimistic target (target = "mean-std", the default):
//                    y = r + gamma (1 - d) [m - beta s],
//                    m = (1/K) sum_k q_k,  s = sqrt((1/K) sum_k (q_k - m)^2)
//   critic loss:     L_Q = sum_k (1/n) sum_i w_i (Q_k(s_i, a_i) - y_i)^2
//
// s is the population standard deviation over the K target critics. m - s
// is the lower bound mu_Q - beta_LB sigma_Q of Optimistic Actor-Critic
// (Ciosek et al., NeurIPS 2019), there over two critics, where beta = 1 is
// exactly the clipped double-Q min of TD3; here over K critics with a
// deterministic actor, a combination of this project's. target = "min"
// or "mean" replace m - beta s by min_k q_k or by m (the reductions of
// vmfer/sdk/nn/ensemble_target.hpp).
//
// Every policy_delay critic steps, on the actor batch:
//
//   actor loss:      L_mu = -(1/n) sum_i (1/K) sum_k Q_k(s_i, mu(s_i))
//   target networks: theta' <- (1 - tau) theta' + tau theta
//
// mu(s) = center + scale .* tanh(f(s)) (vmfer/sdk/nn/tanh_box.hpp). The
// mean of the K critics drives the actor, so the feedback for samplers
// reports actor weights w_ik = 1/K, and dL_mu/da_i = -(1/(n K)) sum_k g_k,i
// with g_k,i = dQ_k(s_i, a)/da at a = mu(s_i): one backward pass per critic
// for the whole batch gives both the loss gradient and the action-gradient
// feedback of the vMF samplers.
#include <vmfer/sdk/nn/actor_critic.hpp>
#include <vmfer/sdk/nn/nn.hpp>
#include <vmfer/sdk/vmfer.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

namespace {

using namespace vmfer::sdk;

class EnsembleDdpg final : public Algorithm {
 public:
  /// The ensemble's, the networks' and the return's parameters
  /// (nn::ActorCriticConfig) and TD3's noise and delay
  /// (nn::DeterministicActorConfig) are the SDK's, which writes their
  /// schema too; the target's are the algorithm's own.
  struct Config : nn::ActorCriticConfig, nn::DeterministicActorConfig {
    Config() {
      num_critics = 5;
      policy_delay = 1;
    }
    std::string target = "mean-std";  ///< min, mean or mean-std
    double beta = 1.0;                ///< weight of the std in mean-std
  };

  static Descriptor descriptor() {
    const Config d;
    // The target reduces all K critics: no target_subset.
    nn::ActorCriticConfig::Own own;
    own.target_subset = false;
    own.after_ensemble = {
        choice("target", d.target, {"min", "mean", "mean-std"},
               "reduction of the K target values: min, mean, or mean - beta "
               "* population std"),
        real("beta", d.beta,
             "weight of the ensemble's std in the mean-std target")
            .range(0, 100)};
    own.last = d.deterministic_schema("(0: DDPG's plain target action)");
    return {"ensemble-ddpg",
            "Ensemble DDPG",
            "1.0.0",
            "Deterministic actor-critic with K critics trained towards the "
            "lower confidence bound mean - beta * std of their targets and "
            "the actor on their mean (actor weights 1/K). Offers per-critic "
            "action gradients (vMFER).",
            d.schema(own),
            {VMFER_EXT_ALGORITHM_FEEDBACK, VMFER_FEEDBACK_ACTION_GRADIENTS,
             VMFER_FEEDBACK_ACTOR_WEIGHTS},
            {}};
  }

  static Config read_config(const Params &p) {
    Config c;
    c.read(p, /*with_target_subset=*/false);
    c.read_deterministic(p);
    c.target = p.string("target");
    c.beta = p.real("beta");
    return c;
  }

  explicit EnsembleDdpg(const AlgorithmContext &ctx)
      : EnsembleDdpg(ctx.setup, read_config(ctx.params), ctx.host) {}

  EnsembleDdpg(const vmfer_algorithm_setup_t &setup, const Config &config,
               Host host)
      : cfg_(config),
        host_(host),
        obs_dim_(int(setup.obs_dim)),
        act_dim_(int(setup.action_dim)),
        max_batch_(int(setup.max_batch_size)),
        rng_(setup.seed) {
    require(cfg_.num_critics >= 2,
            "ensemble-ddpg: num_critics must be >= 2 (got " +
                std::to_string(cfg_.num_critics) + ")");
    require(cfg_.policy_delay >= 1, "ensemble-ddpg: policy_delay must be >= 1");
    require(obs_dim_ >= 1 && act_dim_ >= 1,
            "ensemble-ddpg: empty observation or action");
    require(max_batch_ >= 1, "ensemble-ddpg: max_batch_size must be >= 1");
    target_ = nn::parse_ensemble_target(cfg_.target);
    head_ = nn::TanhBox::for_box(setup.action_low, setup.action_high, act_dim_,
                                 max_batch_);
    low_.assign(setup.action_low, setup.action_low + act_dim_);
    high_.assign(setup.action_high, setup.action_high + act_dim_);
    nn::set_blas_threads(int(std::max<uint32_t>(1, setup.num_threads)));
    const auto hidden =
        std::vector<int>(cfg_.hidden.begin(), cfg_.hidden.end());
    actor_ =
        nn::Mlp(nn::layer_sizes(obs_dim_, hidden, act_dim_), max_batch_, rng_);
    actor_target_ = actor_;
    actor_opt_ = nn::Adam(actor_.num_params(), {float(cfg_.actor_lr)});
    critics_ = nn::CriticEnsemble(obs_dim_, act_dim_, hidden, cfg_.num_critics,
                                  max_batch_, {float(cfg_.critic_lr)}, rng_);
    const std::size_t an = std::size_t(act_dim_) * max_batch_;
    const std::size_t K = std::size_t(cfg_.num_critics);
    action_.assign(an, 0.0f);
    dl_da_.assign(an, 0.0f);
    head_grad_.assign(an, 0.0f);
    gradients_.assign(an * K, 0.0f);
    values_.assign(K * max_batch_, 0.0f);
    target_q_.assign(max_batch_, 0.0f);
    target_std_.assign(max_batch_, 0.0f);
    y_.assign(max_batch_, 0.0f);
  }

  vmfer_algorithm_info_t info() const override {
    return {uint32_t(cfg_.num_critics), 1};
  }

  // Behaviour policy: mu(s) + N(0, (exploration_noise * scale)^2), clipped
  // to the box; evaluation policy: mu(s).
  void act(uint32_t n, const float *obs, bool deterministic,
           float *action_out) override {
    const nn::FlushDenormals no_denormals;  // see nn/denormals.hpp
    require_finite(obs, std::size_t(n) * obs_dim_, "act: obs");
    for (uint32_t start = 0; start < n; start += uint32_t(max_batch_)) {
      const int m = int(std::min<uint32_t>(n - start, uint32_t(max_batch_)));
      float *out = action_out + std::size_t(start) * act_dim_;
      run(actor_, obs + std::size_t(start) * obs_dim_, m);
      head_.apply(actor_.output(), m, out);
      if (deterministic) continue;
      for (int i = 0; i < m; ++i)
        for (int j = 0; j < act_dim_; ++j) {
          float &a = out[std::size_t(i) * act_dim_ + j];
          a += float(cfg_.exploration_noise * head_.scale()[j] * rng_.normal());
          a = std::clamp(a, low_[j], high_[j]);
        }
    }
  }

  void update_critic(const vmfer_batch_t &b, float *td_error_out) override {
    const nn::FlushDenormals no_denormals;
    nn::check_batch(b, obs_dim_, act_dim_, max_batch_, true,
                    "ensemble-ddpg update_critic");
    const int n = int(b.size), K = cfg_.num_critics;
    // a' = clip(mu'(s') + clip(sigma eps, -c, c) .* scale, low, high)
    float *next_action = action_.data();
    run(actor_target_, b.next_obs, n);
    head_.apply(actor_target_.output(), n, next_action);
    const float sigma = float(cfg_.policy_noise), clip = float(cfg_.noise_clip);
    if (sigma > 0.0f)
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < act_dim_; ++j) {
          float &a = next_action[std::size_t(i) * act_dim_ + j];
          const float noise =
              std::clamp(float(sigma * rng_.normal()), -clip, clip);
          a = std::clamp(a + noise * head_.scale()[j], low_[j], high_[j]);
        }
    // q_k = Q'_k(s', a'); y = r + gamma (1 - d) [m - beta s] (or min, mean)
    critics_.target_values(b.next_obs, next_action, n, values_.data());
    nn::ensemble_target(target_, float(cfg_.beta), values_.data(), K, n,
                        target_q_.data(), target_std_.data());
    const float gamma = float(cfg_.discount);
    double spread = 0;
    for (int i = 0; i < n; ++i) {
      y_[i] = b.reward[i] + gamma * (1.0f - b.terminated[i]) * target_q_[i];
      spread += target_std_[i];
    }
    // L_Q = sum_k (1/n) sum_i w_i (Q_k(s_i, a_i) - y_i)^2, one Adam step each.
    const auto stats =
        critics_.td_step(b.obs, b.action, y_.data(), b.weight, n, td_error_out);
    if (!std::isfinite(stats.loss))
      throw NotFinite("ensemble-ddpg: the critic loss is not finite");
    ++critic_updates_;
    host_.metric("critic_loss", stats.loss);
    host_.metric("q_mean", stats.mean_q);
    host_.metric("target_std", spread / n);
  }

  bool actor_update_due() override {
    return critic_updates_ > 0 && critic_updates_ % cfg_.policy_delay == 0;
  }

  void update_actor(const vmfer_batch_t &b) override {
    actor_step(b, nullptr, nullptr, true);
  }

  bool has_action_gradients() const override { return true; }

  void action_gradients(const vmfer_batch_t &b, float *gradients_out,
                        float *weights_out) override {
    actor_step(b, gradients_out, weights_out, false);
  }

  void update_actor_with_gradients(const vmfer_batch_t &b, float *gradients_out,
                                   float *weights_out) override {
    actor_step(b, gradients_out, weights_out, true);
  }

  void save(StateWriter &w) const override {
    w.begin("ensemble-ddpg", 1);
    actor_.save(w);
    actor_target_.save(w);
    actor_opt_.save(w);
    critics_.save(w);
    w.value(critic_updates_);
    w.value(actor_updates_);
    w.value(rng_.state());
  }

  void load(StateReader &r) override {
    r.expect("ensemble-ddpg", 1);
    actor_.load(r);
    actor_target_.load(r);
    actor_opt_.load(r);
    critics_.load(r);
    r.value(critic_updates_);
    r.value(actor_updates_);
    rng_.set_state(r.value<Rng::State>());
  }

 private:
  // net(obs) for n <= max_batch columns.
  void run(nn::Mlp &net, const float *obs, int n) {
    std::memcpy(net.input(), obs, sizeof(float) * std::size_t(n) * obs_dim_);
    net.forward(n);
  }

  // The actor step (train = true) or only its feedback (train = false).
  // gradients_out: K x n x A (critic-major), or nullptr for scratch: the
  // mean-of-K loss needs every critic's gradient either way.
  void actor_step(const vmfer_batch_t &b, float *gradients_out,
                  float *weights_out, bool train) {
    const nn::FlushDenormals no_denormals;
    nn::check_batch(b, obs_dim_, act_dim_, max_batch_, false,
                    train ? "ensemble-ddpg update_actor"
                          : "ensemble-ddpg action_gradients");
    const int n = int(b.size), K = cfg_.num_critics;
    const std::size_t per_critic = std::size_t(n) * act_dim_;
    float *grads = gradients_out ? gradients_out : gradients_.data();
    // a_i = mu(s_i), keeping tanh(f(s_i)) for the head's backward pass.
    run(actor_, b.obs, n);
    head_.forward(actor_.output(), n, action_.data());
    // Q_k(s_i, a_i) and g_k = dQ_k/da: one forward and one backward per k.
    double loss = 0;
    for (int k = 0; k < K; ++k) {
      critics_.forward(k, b.obs, action_.data(), n);
      critics_.action_gradient(k, n, grads + k * per_critic);
      const float *q = critics_.value(k);
      for (int i = 0; i < n; ++i) loss -= q[i];
    }
    loss /= double(n) * K;  // L_mu = -(1/n) sum_i (1/K) sum_k Q_k
    const float inv_k = 1.0f / float(K);
    if (weights_out)  // w_ik = 1/K: the mean of the critics drives the actor
      std::fill(weights_out, weights_out + std::size_t(n) * K, inv_k);
    if (!std::isfinite(loss))
      throw NotFinite("ensemble-ddpg: the actor loss is not finite");
    if (!train) return;
    // dL_mu/da_i = -(1/(n K)) sum_k g_k,i, then through the tanh head:
    // dL_mu/dz = dL_mu/da .* scale .* (1 - tanh(z)^2).
    const float c = -inv_k / float(n);
    for (std::size_t at = 0; at < per_critic; ++at) dl_da_[at] = c * grads[at];
    for (int k = 1; k < K; ++k) {
      const float *g = grads + k * per_critic;
      for (std::size_t at = 0; at < per_critic; ++at) dl_da_[at] += c * g[at];
    }
    head_.backward(dl_da_.data(), n, head_grad_.data());
    actor_.backward(n, head_grad_.data(), /*param_grads=*/true);
    actor_opt_.step(actor_.params(), actor_.grads());
    // theta' <- (1 - tau) theta' + tau theta, for the actor and every critic.
    const float tau = float(cfg_.tau);
    actor_target_.soft_update_from(actor_, tau);
    critics_.soft_update(tau);
    ++actor_updates_;
    host_.metric("actor_loss", loss);
  }

  Config cfg_;
  Host host_;
  int obs_dim_, act_dim_, max_batch_;
  nn::EnsembleTarget target_ = nn::EnsembleTarget::kMeanMinusStd;
  std::vector<float> low_, high_;
  Rng rng_;
  nn::TanhBox head_;
  nn::Mlp actor_, actor_target_;
  nn::Adam actor_opt_;
  nn::CriticEnsemble critics_;
  // Scratch, sized once: max_batch x A each, K x max_batch x A,
  // K x max_batch, max_batch each.
  std::vector<float> action_, dl_da_, head_grad_, gradients_, values_,
      target_q_, target_std_, y_;
  uint64_t critic_updates_ = 0, actor_updates_ = 0;
};

}  // namespace

VMFER_PLUGIN_LIBRARY(EnsembleDdpg)
