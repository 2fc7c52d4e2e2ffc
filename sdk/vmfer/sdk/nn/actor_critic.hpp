// vmfer/sdk/nn/actor_critic.hpp -- the plumbing of an off-policy
// actor-critic with an ensemble of K critics on the SDK's networks: what
// td3, sac and redq (plugins/algorithms/) share, so that each of their files
// holds its algorithm and little else.
//
// Read by authors of such algorithms. A class derives from ActorCritic (or
// from SoftActorCritic, soft_actor_critic.hpp), builds its actor and then
// the critics with make_critics() in its constructor (in that order: the
// random generator initialises the networks one after the other), and
// overrides:
//
//   act_batch(obs, n, deterministic, out)   its two policies, n <= max_batch
//   critic_step(batch, td_error_out)        the target y, then fit_critics()
//   actor_update_due()                      its schedule
//   actor_step(batch, gradients, weights, train)
//                                           the actor loss and step (train)
//                                           and the feedback: with gradients
//                                           non-null every critic's
//                                           g_k = dQ_k/da at a_i = action_,
//                                           with weights non-null the n x K
//                                           weights w_ik of the critics in
//                                           the actor loss
//   state(parts)                            its own parts of the state blob
//
// ActorCritic does the rest, once for all of them:
//   - the checks of the setup and of the ensemble's parameters (K >= 2,
//     0 <= M <= K, a finite action box with low < high), whose messages
//     start with the plugin id; center = (high + low)/2, scale = (high -
//     low)/2;
//   - the compute threads (the setup's num_threads, workers.hpp): the K
//     critics side by side, BLAS on one thread, the same bits as one thread;
//     workers() for the passes of one network that an algorithm splits over
//     them (the actor's: Mlp::forward(n, workers()), backward(..,
//     workers()), Adam::step(.., workers()), soft_update_from(.., workers()));
//   - act() in chunks of at most max_batch; update_critic() and the actor
//     calls with denormals flushed (denormals.hpp) and the batch checked
//     (check_batch, critics.hpp) before the algorithm's code runs;
//   - the feedback for samplers: has_action_gradients(), the actor actions
//     a_i (action_) and critic_values(), from which the SDK's glue makes
//     vmfer.algorithm.feedback/1 (action gradients, actor weights, actor
//     actions) and vmfer.algorithm.critic-values/1 (offers() lists them for
//     the descriptor);
//   - the state blob: the tag (the plugin id) and version 1, the parts that
//     state() lists, then the update counters and the random generator;
//   - the parameters every such algorithm has (ActorCriticConfig);
//   - the pieces of the math that the three share, each with its equation
//     beside it: min_target(), fit_critics(), critic_gradients().
//
// Link vmfer::nn (sdk/vmfer/sdk/nn/nn.cmake).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <vmfer/sdk/algorithm.hpp>
#include <vmfer/sdk/error.hpp>
#include <vmfer/sdk/host.hpp>
#include <vmfer/sdk/params.hpp>
#include <vmfer/sdk/rng.hpp>
#include <vmfer/sdk/state.hpp>

#include "blas.hpp"
#include "critics.hpp"
#include "denormals.hpp"
#include "workers.hpp"

namespace vmfer::sdk::nn {

/// An algorithm's own schema entries, by where they stand among those of
/// ActorCriticConfig, in the order ActorCriticConfig::schema() lists them:
///
///   num_critics, target_subset   the ensemble (target_subset = false
///                                leaves M out, for a target over all K)
///   after_ensemble
///   hidden, actor_lr, critic_lr  the networks
///   after_networks
///   discount, tau                the return and the target networks
///   last
struct OwnParams {
  std::vector<Param> after_ensemble = {};
  std::vector<Param> after_networks = {};
  std::vector<Param> last = {};
  bool target_subset = true;
};

/// The hyperparameters of every ensemble actor-critic, with the defaults of
/// TD3 and SAC; an algorithm's Config derives from it, adds its own and
/// sets its defaults in its constructor. The schema of these parameters is
/// written here once (schema()), and the algorithm's descriptor names only
/// its own, by where they stand among them (Own).
struct ActorCriticConfig {
  int num_critics = 2;    ///< K, ensemble size (>= 2)
  int target_subset = 0;  ///< M critics in the target min; 0 = all K
  std::vector<int64_t> hidden = {256, 256};  ///< hidden layer sizes
  double actor_lr = 3e-4;   ///< Adam learning rate of the actor
  double critic_lr = 3e-4;  ///< Adam learning rate of the critics
  double discount = 0.99;   ///< gamma
  double tau = 0.005;       ///< Polyak rate of the target networks

  /// Where an algorithm's own parameters stand among these (OwnParams).
  using Own = OwnParams;

  /// The descriptor's parameters: the shared ones, with this config's values
  /// as defaults, and the algorithm's own where own puts them.
  std::vector<Param> schema(const Own &own = {}) const {
    return schema(own, "actor", "target networks");
  }

  /// Reads the parameters above (the descriptor declares them).
  void read(const Params &p) { read(p, true); }

  /// Reads them from a schema made with Own::target_subset =
  /// with_target_subset (without it, target_subset keeps its value).
  void read(const Params &p, bool with_target_subset) {
    num_critics = int(p.integer("num_critics"));
    if (with_target_subset) target_subset = int(p.integer("target_subset"));
    hidden = p.int_list("hidden");
    actor_lr = p.real("actor_lr");
    critic_lr = p.real("critic_lr");
    discount = p.real("discount");
    tau = p.real("tau");
  }

 protected:
  /// schema() with the words of the docs that differ between families: what
  /// the actor is called ("actor", "policy") and which networks have targets
  /// ("target networks", "target critics").
  std::vector<Param> schema(const Own &own, const char *actor,
                            const char *targets) const {
    std::vector<Param> out;
    auto add = [&out](const std::vector<Param> &more) {
      out.insert(out.end(), more.begin(), more.end());
    };
    out.push_back(integer("num_critics", num_critics, "K, number of critics")
                      .range(2, 64));
    if (own.target_subset)
      out.push_back(
          integer("target_subset", target_subset,
                  "M critics drawn at random for the target min; 0 = all")
              .range(0, 64));
    add(own.after_ensemble);
    out.push_back(int_list("hidden", hidden,
                           "hidden layer sizes of every network, e.g. [256, "
                           "256]")
                      .range(1, 65536));
    out.push_back(real("actor_lr", actor_lr,
                       std::string("Adam learning rate of the ") + actor)
                      .at_least(0));
    out.push_back(
        real("critic_lr", critic_lr, "Adam learning rate of the critics")
            .at_least(0));
    add(own.after_networks);
    out.push_back(real("discount", discount, "discount gamma").range(0, 1));
    out.push_back(real("tau", tau, std::string("Polyak rate of the ") + targets)
                      .range(0, 1));
    add(own.last);
    return out;
  }
};

/// The parameters of a deterministic actor in the action box, TD3's
/// (Fujimoto et al. 2018), with its defaults: the target policy smoothing,
/// the behaviour noise (both in half box widths) and the policy delay. An
/// algorithm's Config that has them derives from it as well.
struct DeterministicActorConfig {
  double policy_noise = 0.2;       ///< sigma of target smoothing (x scale)
  double noise_clip = 0.5;         ///< c, clip of the smoothing noise (x scale)
  int policy_delay = 2;            ///< critic steps per actor step
  double exploration_noise = 0.1;  ///< behaviour noise std (x scale)

  /// Their schema entries, with this config's values as defaults (for
  /// OwnParams::last); note is added to the doc of policy_noise.
  std::vector<Param> deterministic_schema(const std::string &note = "") const {
    return {real("policy_noise", policy_noise,
                 "std of the target policy smoothing noise, in half box "
                 "widths" +
                     (note.empty() ? note : " " + note))
                .at_least(0),
            real("noise_clip", noise_clip,
                 "clip of the smoothing noise, in half box widths")
                .at_least(0),
            integer("policy_delay", policy_delay,
                    "critic updates per actor and target update")
                .range(1, 1000),
            real("exploration_noise", exploration_noise,
                 "std of the behaviour noise, in half box widths")
                .at_least(0)};
  }

  /// Reads them (the descriptor declares them).
  void read_deterministic(const Params &p) {
    policy_noise = p.real("policy_noise");
    noise_clip = p.real("noise_clip");
    policy_delay = int(p.integer("policy_delay"));
    exploration_noise = p.real("exploration_noise");
  }
};

/// One list of the parts of a state blob, for both directions: the parts
/// (networks, optimisers, critic ensembles: anything with save() and
/// load(); plain numbers) are written in order by save() and read back in
/// the same order by load().
class StateParts {
 public:
  explicit StateParts(StateWriter &w) : w_(&w) {}
  explicit StateParts(StateReader &r) : r_(&r) {}
  template <class... T>
  void operator()(T &...parts) {
    (part(parts), ...);
  }

 private:
  template <class T>
  void part(T &x) {
    if constexpr (std::is_arithmetic_v<T>) {
      if (w_)
        w_->value(x);
      else
        r_->value(x);
    } else {
      if (w_)
        x.save(*w_);
      else
        x.load(*r_);
    }
  }
  StateWriter *w_ = nullptr;
  StateReader *r_ = nullptr;
};

class ActorCritic : public Algorithm {
 public:
  /// The extensions and feedback kinds an ActorCritic offers, for the
  /// descriptor.
  static std::vector<std::string> offers() {
    return {VMFER_EXT_ALGORITHM_FEEDBACK, VMFER_EXT_ALGORITHM_CRITIC_VALUES,
            VMFER_FEEDBACK_ACTION_GRADIENTS, VMFER_FEEDBACK_ACTOR_ACTIONS,
            VMFER_FEEDBACK_ACTOR_WEIGHTS};
  }

  /// The descriptor of an ActorCritic plugin: its id, name, description and
  /// parameters (its Config's schema()), version 1.0.0 unless given, and
  /// what an ActorCritic offers (offers()).
  static Descriptor describe(std::string id, std::string name,
                             std::string description, std::vector<Param> params,
                             std::string version = "1.0.0") {
    return {std::move(id),
            std::move(name),
            std::move(version),
            std::move(description),
            std::move(params),
            offers(),
            {}};
  }

  /// A Config read from the host's parameters by its read(), for the
  /// constructor from an AlgorithmContext.
  template <class Config>
  static Config read_config(const Params &p) {
    Config c;
    c.read(p);
    return c;
  }

  /// K critics, one critic update per environment step.
  vmfer_algorithm_info_t info() const override {
    return {uint32_t(num_critics_), 1};
  }

  void act(uint32_t n, const float *obs, bool deterministic,
           float *action_out) override {
    const FlushDenormals no_denormals;  // see nn/denormals.hpp
    require_finite(obs, std::size_t(n) * obs_dim_, "act: obs");
    for (uint32_t start = 0; start < n; start += uint32_t(max_batch_)) {
      const int m = int(std::min<uint32_t>(n - start, uint32_t(max_batch_)));
      act_batch(obs + std::size_t(start) * obs_dim_, m, deterministic,
                action_out + std::size_t(start) * act_dim_);
    }
  }

  void update_critic(const vmfer_batch_t &b, float *td_error_out) override {
    const FlushDenormals no_denormals;  // see nn/denormals.hpp
    check_batch(b, obs_dim_, act_dim_, max_batch_, true, critic_what_.c_str());
    critic_step(b, td_error_out);
  }

  void update_actor(const vmfer_batch_t &b) override {
    checked_actor_step(b, nullptr, nullptr, true);
  }

  bool has_action_gradients() const override { return true; }

  void action_gradients(const vmfer_batch_t &b, float *gradients_out,
                        float *weights_out) override {
    checked_actor_step(b, gradients_out, weights_out, false);
  }

  void update_actor_with_gradients(const vmfer_batch_t &b, float *gradients_out,
                                   float *weights_out) override {
    checked_actor_step(b, gradients_out, weights_out, true);
  }

  /// The a_i of the last actor step (n x A): where the action gradients were
  /// taken.
  const float *actor_actions() const override { return action_.data(); }
  const float *last_actions() const { return action_.data(); }

  bool has_critic_values() const override { return true; }

  // Q_k(s_i, a_i) of the critics (not the targets); touches only the
  // critics' forward buffers, which every update recomputes.
  void critic_values(uint32_t n, const float *obs, const float *act,
                     float *q_out) override {
    const FlushDenormals no_denormals;  // as in the updates
    critics_.values(obs, act, int(n), q_out);
  }

  void save(StateWriter &w) const override {
    w.begin(id_, 1);
    StateParts parts(w);
    // state() only reads the parts when writing.
    const_cast<ActorCritic *>(this)->state(parts);
    w.value(critic_updates_);
    w.value(actor_updates_);
    w.value(rng_.state());
  }

  void load(StateReader &r) override {
    r.expect(id_, 1);
    StateParts parts(r);
    state(parts);
    r.value(critic_updates_);
    r.value(actor_updates_);
    rng_.set_state(r.value<Rng::State>());
  }

  uint64_t critic_updates() const { return critic_updates_; }
  uint64_t actor_updates() const { return actor_updates_; }
  int num_critics() const { return num_critics_; }
  CriticEnsemble &critics() { return critics_; }

 protected:
  /// Checks the setup and the ensemble's parameters; id names the plugin in
  /// messages and tags the state blob.
  ActorCritic(std::string id, const vmfer_algorithm_setup_t &setup,
              const ActorCriticConfig &config, Host host)
      : host_(host),
        obs_dim_(int(setup.obs_dim)),
        act_dim_(int(setup.action_dim)),
        max_batch_(int(setup.max_batch_size)),
        rng_(setup.seed),
        id_(std::move(id)),
        critic_what_(id_ + " update_critic"),
        actor_what_(id_ + " update_actor"),
        gradients_what_(id_ + " action_gradients"),
        num_critics_(config.num_critics),
        target_size_(config.target_subset > 0 ? config.target_subset
                                              : config.num_critics),
        hidden_(config.hidden.begin(), config.hidden.end()),
        critic_lr_(config.critic_lr) {
    require(num_critics_ >= 2, id_ + ": num_critics must be >= 2 (got " +
                                   std::to_string(num_critics_) + ")");
    require(config.target_subset >= 0 && config.target_subset <= num_critics_,
            id_ + ": target_subset must be in 0..num_critics");
    require(obs_dim_ >= 1 && act_dim_ >= 1,
            id_ + ": empty observation or action");
    require(max_batch_ >= 1, id_ + ": max_batch_size must be >= 1");
    require(setup.action_low && setup.action_high,
            id_ + ": action box is NULL");
    for (int j = 0; j < act_dim_; ++j) {
      const float lo = setup.action_low[j], hi = setup.action_high[j];
      require(std::isfinite(lo) && std::isfinite(hi) && lo < hi,
              id_ + ": the action box must be finite with low < high");
      low_.push_back(lo);
      high_.push_back(hi);
      center_.push_back(0.5f * (hi + lo));
      scale_.push_back(0.5f * (hi - lo));
    }
    // The threads compute whole critics or ranges of one network's pass,
    // each with one BLAS thread, so that the results do not depend on their
    // number (workers.hpp).
    set_blas_threads(1);
    const int threads = int(std::max<uint32_t>(1, setup.num_threads));
    if (threads > 1)
      workers_ = std::make_unique<Workers>(std::min(threads, num_critics_));
    const std::size_t an = std::size_t(act_dim_) * max_batch_;
    action_.assign(an, 0.0f);
    gradients_.assign(an * num_critics_, 0.0f);
    target_q_.assign(max_batch_, 0.0f);
    y_.assign(max_batch_, 0.0f);
    subset_.assign(num_critics_, 0);
    scratch_.assign(num_critics_, 0);
  }

  // --- what an algorithm implements ----------------------------------------

  /// Its policies for n <= max_batch observations: behaviour
  /// (deterministic = false) or evaluation.
  virtual void act_batch(const float *obs, int n, bool deterministic,
                         float *action_out) = 0;
  /// One critic update on a checked batch: the target y, then fit_critics().
  virtual void critic_step(const vmfer_batch_t &b, float *td_error_out) = 0;
  /// The actor step (train = true) or only its feedback (train = false) on
  /// a checked batch; writes the a_i it takes the gradients at to action_.
  /// gradients_out: K x n x A (critic-major), or nullptr when only the
  /// update is wanted; weights_out: n x K, or nullptr.
  virtual void actor_step(const vmfer_batch_t &b, float *gradients_out,
                          float *weights_out, bool train) = 0;
  /// Lists the algorithm's parts of the state blob, e.g.
  /// parts(actor_, actor_opt_, critics_).
  virtual void state(StateParts &parts) = 0;

  // --- the pieces the algorithms share --------------------------------------

  /// The K critics with their targets and optimisers, from the hidden sizes
  /// and critic_lr; call after building the actor.
  void make_critics() {
    critics_ = CriticEnsemble(obs_dim_, act_dim_, hidden_, num_critics_,
                              max_batch_, {float(critic_lr_)}, rng_);
    critics_.set_workers(workers_.get());
  }
  const std::vector<int> &hidden() const { return hidden_; }

  /// out_i = min_{k in S} Q'_k(s_i, a_i) of the target critics, with S all
  /// K critics or, for target_subset = M > 0, M of them drawn uniformly
  /// without replacement at every call.
  void min_target(const float *obs, const float *act, int n, float *out) {
    random_subset(rng_, uint32_t(num_critics_), uint32_t(target_size_),
                  scratch_, subset_.data());
    critics_.target_min(obs, act, n, subset_.data(), target_size_, out);
  }

  /// L_Q = sum_k (1/n) sum_i w_i (Q_k(s_i, a_i) - y_i)^2, w_i the batch's
  /// weights: one Adam step per critic. td_error_out (nullptr allowed):
  /// (1/K) sum_k |Q_k(s_i, a_i) - y_i| before the step. Counts the update
  /// and reports critic_loss and q_mean.
  void fit_critics(const vmfer_batch_t &b, const float *y,
                   float *td_error_out) {
    const auto stats = critics_.td_step(b.obs, b.action, y, b.weight,
                                        int(b.size), td_error_out);
    check_loss(stats.loss, "critic");
    ++critic_updates_;
    host_.metric("critic_loss", stats.loss);
    host_.metric("q_mean", stats.mean_q);
  }

  /// Q_k(s_i, a_i) (critics().value(k)) and g_k = dQ_k/da at a_i = action_
  /// for the first count critics, one forward and one backward pass each for
  /// the whole batch, into gradients_out (K x n x A, critic-major) or, when
  /// it is nullptr, into a buffer of the class's. Returns the gradients.
  /// Several critics run side by side on the threads; a single one (count
  /// = 1) has its passes split over them.
  float *critic_gradients(const float *obs, int n, int count,
                          float *gradients_out) {
    float *grads = gradients_out ? gradients_out : gradients_.data();
    const std::size_t per_critic = std::size_t(n) * act_dim_;
    if (count == 1) {
      critics_.forward(0, obs, action_.data(), n, workers());
      critics_.action_gradient(0, n, grads, workers());
      return grads;
    }
    critics_.each(count, [&](int k) {
      critics_.forward(k, obs, action_.data(), n);
      critics_.action_gradient(k, n, grads + k * per_critic);
    });
    return grads;
  }

  /// The compute threads (nullptr with one thread), for splitting the
  /// passes of one network over them; only from outside critics().each()
  /// and the other ensemble calls that run on them.
  Workers *workers() const { return workers_.get(); }

  /// Throws NotFinite unless the critic or actor loss is finite.
  void check_loss(double loss, const char *which) const {
    if (!std::isfinite(loss))
      throw NotFinite(id_ + ": the " + which + " loss is not finite");
  }

  /// Counts an actor update and reports actor_loss.
  void count_actor_update(double loss) {
    ++actor_updates_;
    host_.metric("actor_loss", loss);
  }

  Host host_;
  int obs_dim_, act_dim_, max_batch_;
  std::vector<float> low_, high_, center_, scale_;  ///< the action box
  Rng rng_;
  CriticEnsemble critics_;
  // Sized once from max_batch: the actor's actions a_i (n x A; also the
  // scratch of the target actions a'), the target min (n) and y (n).
  std::vector<float> action_, target_q_, y_;

 private:
  void checked_actor_step(const vmfer_batch_t &b, float *gradients_out,
                          float *weights_out, bool train) {
    const FlushDenormals no_denormals;  // see nn/denormals.hpp
    check_batch(b, obs_dim_, act_dim_, max_batch_, false,
                train ? actor_what_.c_str() : gradients_what_.c_str());
    actor_step(b, gradients_out, weights_out, train);
  }

  std::unique_ptr<Workers> workers_;  // null with one thread
  std::string id_, critic_what_, actor_what_, gradients_what_;
  int num_critics_, target_size_;
  std::vector<int> hidden_;
  double critic_lr_;
  std::vector<float> gradients_;  // K x max_batch x A
  std::vector<uint32_t> subset_, scratch_;
  uint64_t critic_updates_ = 0, actor_updates_ = 0;
};

}  // namespace vmfer::sdk::nn
