// vmf-uncertainty, vmf-rank: von Mises-Fisher experience resampling (vMFER;
// Zhu et al., "vMFER: von Mises-Fisher Experience Resampling Based on
// Uncertainty of Gradient Directions for Policy Improvement of Actor-Critic
// Algorithms", AAMAS/IJCAI 2024, arXiv 2405.08638).
//
// These samplers serve the actor stream. For each transition j of an actor
// batch the algorithm reports the K >= 2 action gradients
// g_k(s_j) = dQ_k(s_j, a)/da at the actor's action (feedback kind
// vmfer.feedback.action-gradients/1, K x n x d, critic-major) and, when it
// offers them, the weights w_jk of the critics in its actor loss
// (vmfer.feedback.actor-weights/1; without them the first critic drives).
// From them (vmfer/sdk/replay/vmf.hpp):
//
//   x_k = g_k / (||g_k|| + 1e-9),  xbar = (1/K) sum_k x_k,  R = ||xbar||,
//   mu = xbar / R,  kappa = R (d - R^2) / (1 - R^2)   (diagnostics only)
//   x = unit(sum_k w_jk g_k)       the direction that moves the actor
//   p_j = exp(R mu . x) = exp(xbar . x)
//
// vmf-uncertainty (paper Eq. 1):  P(j) = p_j / sum_i p_i        (sum-tree)
// vmf-rank        (paper Eq. 2):  P(j) = rank_j^-alpha / sum_r r^-alpha,
//                                 rank 1 = largest p, alpha = 1 in the paper
//                                 (order-statistic B+tree + exact inverse CDF)
//
// Sampling is with replacement; the returned importance weights are 1: the
// actor loss on a vMF batch is the plain mean, as in the reference code.
//
// Unseen transitions (new, or a slot the ring buffer overwrote) start from
// initial_priority: "one" = exp(0) = 1, the reference code's value (for K = 2
// the lowest possible p), or "max" = the largest p seen so far (1 before
// any feedback), PER's rule. Feedback for an old generation is ignored.
//
// Refresh: batches_per_actor_update = B is the total number of batches the
// host draws from this sampler per actor update (vmfer.sampler.refresh/1). The
// first B - 1 batches only get their gradients computed (no network update) and
// their priorities refreshed; the actor is trained on the last, whose gradients
// (from the same backward pass) refresh its priorities too. B = 1 (default, the
// reference code's default) draws one batch; the paper's runs of the
// uncertainty variant used 10.
//
// The draws, the generations and the state are the SDK's prioritised base
// (vmfer/sdk/replay/prioritised.hpp); here is the rule.
//
// Metrics, reported per update() over the samples of the feedback:
// kappa_mean/min/max, r_mean/min/max, priority_mean, and ess_frac =
// (effective sample size of P) / N = (sum P)^2 / (N sum P^2).
#include <vmfer/sdk/replay/prioritised.hpp>
#include <vmfer/sdk/replay/vmf.hpp>
#include <vmfer/sdk/vmfer.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <type_traits>
#include <vector>

namespace {

using namespace vmfer::sdk;
using replay::Prioritised;
using replay::RankIndex;
using replay::SumIndex;

/// Running mean, smallest and largest of one statistic over a feedback.
struct Spread {
  double sum = 0, min = std::numeric_limits<double>::infinity(), max = 0;
  void add(double v) {
    sum += v;
    min = std::min(min, v);
    max = std::max(max, v);
  }
};

/// vmf-uncertainty over the sum index (Index = SumIndex), vmf-rank over the
/// rank index (RankIndex): the same rule, p_j = exp(xbar . x).
template <class Index>
class Vmf final : public Prioritised<Index> {
  static constexpr bool kRank = std::is_same_v<Index, RankIndex>;
  using Base = Prioritised<Index>;

 public:
  static Descriptor descriptor() {
    std::vector<Param> params = {
        choice("initial_priority", "one", {"one", "max"},
               "priority of transitions not yet evaluated: one = exp(0) = 1 "
               "(reference code), max = largest priority seen so far"),
        integer("batches_per_actor_update", 1,
                "batches drawn from this sampler per actor update, including "
                "the one trained on; the other B - 1 only refresh priorities "
                "(reference code 1, paper 10)")
            .range(1, 1000)};
    if (kRank)
      params.push_back(
          real("alpha", 1.0,
               "rank exponent: P(j) proportional to rank^-alpha (paper: 1)")
              .range(0.0, 10.0));
    return {kRank ? "vmf-rank" : "vmf-uncertainty",
            kRank ? "vMFER (rank)" : "vMFER (uncertainty)",
            "1.0.0",
            kRank ? "von Mises-Fisher experience resampling, rank variant "
                    "(Zhu et al. 2024, Eq. 2): draws actor-update transitions "
                    "with P(j) proportional to 1 / rank of exp(R mu . x) "
                    "(rank 1 = most agreed gradient direction), through an "
                    "order-statistic tree and an exact inverse CDF, O(log N) "
                    "without re-sorting. Needs an ensemble algorithm that "
                    "reports per-critic action gradients."
                  : "von Mises-Fisher experience resampling, uncertainty "
                    "variant (Zhu et al. 2024, Eq. 1): draws actor-update "
                    "transitions with P(j) proportional to exp(R mu . x), "
                    "where R and mu are the mean resultant length and "
                    "direction of the K critics' unit action gradients and x "
                    "the direction of the actor loss's gradient; sum-tree, "
                    "O(log N). Needs an ensemble algorithm that reports "
                    "per-critic action gradients.",
            std::move(params),
            {VMFER_EXT_SAMPLER_REFRESH},
            {VMFER_FEEDBACK_ACTION_GRADIENTS}};
  }

  explicit Vmf(const SamplerContext &ctx)
      : Base(ctx, make_settings(ctx)),
        init_max_(ctx.params.string("initial_priority") == "max"),
        batches_(static_cast<uint32_t>(
            ctx.params.integer("batches_per_actor_update"))) {
    const std::string &id = this->settings().id;
    const auto *grads =
        vmfer_feedback_source_find(ctx.setup.sources, ctx.setup.source_count,
                                   VMFER_FEEDBACK_ACTION_GRADIENTS);
    if (!grads || !grads->shape)
      throw InvalidArgument(
          id +
          ": needs the per-critic action gradients of an ensemble algorithm "
          "(feedback kind " VMFER_FEEDBACK_ACTION_GRADIENTS
          "), which this stream does not deliver: use it as the actor "
          "sampler of an algorithm that offers them (td3, sac, redq)");
    const auto &shape =
        *static_cast<const vmfer_feedback_action_gradients_shape_t *>(
            grads->shape);
    num_critics_ = shape.num_critics;
    action_dim_ = shape.action_dim;
    if (num_critics_ < 2)
      throw InvalidArgument(
          id + ": needs an ensemble of at least 2 critics (the algorithm has " +
          std::to_string(num_critics_) +
          "): the vMF fit measures how far the critics' action gradients "
          "agree in direction");
    if (action_dim_ < 1)
      throw InvalidArgument(id + ": action gradients of size 0");
    weights_ =
        vmfer_feedback_source_find(ctx.setup.sources, ctx.setup.source_count,
                                   VMFER_FEEDBACK_ACTOR_WEIGHTS) != nullptr;
    scratch_.resize(2 * static_cast<std::size_t>(action_dim_));
  }

  std::vector<std::string> feedback() const override {
    if (weights_)
      return {VMFER_FEEDBACK_ACTION_GRADIENTS, VMFER_FEEDBACK_ACTOR_WEIGHTS};
    return {VMFER_FEEDBACK_ACTION_GRADIENTS};
  }
  uint32_t batches_per_actor_update() const override { return batches_; }

 protected:
  double initial_priority() const override {
    return init_max_ ? this->largest_seen() : 1.0;
  }

  /// p_j of every sample from its K action gradients (vmf_fit), and the
  /// spreads of kappa, R and p for report().
  void priorities(const vmfer_feedback_t &fb, double *p) override {
    const std::string &id = this->settings().id;
    const auto *ag =
        replay::action_gradients_block(id, fb, num_critics_, action_dim_);
    if (!ag)
      throw InvalidArgument(id + ": update: feedback without action gradients");
    const auto *aw =
        weights_ ? replay::actor_weights_block(id, fb, num_critics_) : nullptr;
    if (weights_ && !aw)
      throw InvalidArgument(
          id + ": update: action gradients without the actor weights");
    kappa_ = r_ = Spread{};
    p_sum_ = 0;
    for (uint32_t i = 0; i < fb.size; ++i) {
      const replay::VmfStats s = replay::vmf_fit(
          ag->gradients, num_critics_, fb.size, action_dim_, i,
          aw ? aw->weights + std::size_t(i) * num_critics_ : nullptr,
          scratch_.data());
      p[i] = s.priority;
      kappa_.add(s.kappa);
      r_.add(s.r);
      p_sum_ += s.priority;
    }
  }

  void report(const vmfer_feedback_t &fb) override {
    const double n = fb.size;
    const Host &host = this->host();
    host.metric("kappa_mean", kappa_.sum / n);
    host.metric("kappa_min", kappa_.min);
    host.metric("kappa_max", kappa_.max);
    host.metric("r_mean", r_.sum / n);
    host.metric("r_min", r_.min);
    host.metric("r_max", r_.max);
    host.metric("priority_mean", p_sum_ / n);
    const uint64_t count = this->book().count();
    if (count > 0) host.metric("ess_frac", this->index().ess_fraction(count));
  }

 private:
  static replay::Settings make_settings(const SamplerContext &ctx) {
    replay::Settings s;
    s.id = kRank ? "vmf-rank" : "vmf-uncertainty";
    if (kRank) s.rank_alpha = ctx.params.real("alpha");
    return s;
  }

  bool init_max_;
  uint32_t batches_;
  uint32_t num_critics_ = 0, action_dim_ = 0;  // K and d of the gradients
  bool weights_ = false;         // the stream delivers the actor weights
  std::vector<double> scratch_;  // 2 d: vmf_fit's work space
  Spread kappa_, r_;             // of the last feedback's samples
  double p_sum_ = 0;
};

using VmfUncertainty = Vmf<SumIndex>;
using VmfRank = Vmf<RankIndex>;

}  // namespace

VMFER_PLUGIN_LIBRARY(VmfUncertainty, VmfRank)
