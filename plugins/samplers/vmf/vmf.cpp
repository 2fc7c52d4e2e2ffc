// vmf-uncertainty, vmf-rank: von Mises-Fisher experience resampling (vMFER;
// Zhu et al., "vMFER: von Mises-Fisher Experience Resampling Based on
// Uncertainty of Gradient Directions for Policy Improvement of Actor-Critic
// Algorithms", AAMAS/IJCAI 2024, arXiv 2405.08638).
//
// These samplers serve the actor stream. For each transition j of an actor
// batch the algorithm reports the K >= 2 action gradients
// g_k(s_j) = dQ_k(s_j, a)/da at the actor's action (feedback kind
// vmfer.feedback.action-gradients/1, critic-major [K][n][d]) and, when it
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
// Metrics, reported per update() over the samples of the feedback:
// kappa_mean/min/max, r_mean/min/max, priority_mean, and ess_frac =
// (effective sample size of P) / N = (sum P)^2 / (N sum P^2).
#include <vmfer/sdk/replay/rank_tree.hpp>
#include <vmfer/sdk/replay/slots.hpp>
#include <vmfer/sdk/replay/sum_tree.hpp>
#include <vmfer/sdk/replay/vmf.hpp>
#include <vmfer/sdk/vmfer.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace {

using namespace vmfer::sdk;
using replay::action_gradients_block;
using replay::actor_weights_block;
using replay::check_feedback;
using replay::check_insert;
using replay::rank_context;
using replay::RankCdf;
using replay::RankTree;
using replay::SlotBook;
using replay::SumTree;
using replay::VmfStats;

/// Parameters shared by both vMF samplers.
std::vector<Param> common_params() {
  return {choice("initial_priority", "one", {"one", "max"},
                 "priority of transitions not yet evaluated: one = exp(0) = 1 "
                 "(reference code), max = largest priority seen so far"),
          integer("batches_per_actor_update", 1,
                  "batches drawn from this sampler per actor update, including "
                  "the one trained on; the other B - 1 only refresh priorities "
                  "(reference code 1, paper 10)")
              .range(1, 1000)};
}

/// What both samplers share: parameters, slot book, feedback validation,
/// the vMF fit of each sample and the diagnostics. The priority structure
/// (sum-tree or rank tree) is the derived class's.
class VmfBase : public Sampler {
 public:
  VmfBase(const SamplerContext &ctx, std::string id)
      : id_(std::move(id)),
        setup_(ctx.setup),
        host_(ctx.host),
        init_max_(ctx.params.string("initial_priority") == "max"),
        batches_(static_cast<uint32_t>(
            ctx.params.integer("batches_per_actor_update"))),
        book_(setup_.capacity),
        rng_(setup_.seed) {
    const auto *grads =
        vmfer_feedback_source_find(ctx.setup.sources, ctx.setup.source_count,
                                   VMFER_FEEDBACK_ACTION_GRADIENTS);
    if (!grads || !grads->shape)
      throw InvalidArgument(
          id_ +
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
          id_ +
          ": needs an ensemble of at least 2 critics (the algorithm has " +
          std::to_string(num_critics_) +
          "): the vMF fit measures how far the critics' action gradients "
          "agree in direction");
    if (action_dim_ < 1)
      throw InvalidArgument(id_ + ": action gradients of size 0");
    weights_ =
        vmfer_feedback_source_find(ctx.setup.sources, ctx.setup.source_count,
                                   VMFER_FEEDBACK_ACTOR_WEIGHTS) != nullptr;
    setup_.sources = nullptr;  // valid only during create
    setup_.source_count = 0;
    scratch_.resize(2 * static_cast<std::size_t>(action_dim_));
    fresh_.resize(setup_.max_batch_size);
    draws_.resize(std::max<uint32_t>(1, setup_.max_batch_size));
    batch_slot_.resize(setup_.max_batch_size);
    batch_p_.resize(setup_.max_batch_size);
  }

  std::vector<std::string> feedback() const override {
    if (weights_)
      return {VMFER_FEEDBACK_ACTION_GRADIENTS, VMFER_FEEDBACK_ACTOR_WEIGHTS};
    return {VMFER_FEEDBACK_ACTION_GRADIENTS};
  }
  uint32_t batches_per_draw() const override { return batches_; }

  void insert(uint32_t n, const uint64_t *slot, const uint64_t *gen) override {
    check_insert(id_, n, slot, setup_.capacity);
    const double p0 = initial();
    for (uint32_t i = 0; i < n; ++i) {
      book_.insert(slot[i], gen[i]);
      store(slot[i], p0);
    }
  }

  void update(const vmfer_feedback_t &fb) override {
    check_feedback(id_, fb, setup_.capacity, setup_.max_batch_size);
    const auto *ag = action_gradients_block(id_, fb, num_critics_, action_dim_);
    if (!ag)
      throw InvalidArgument(id_ +
                            ": update: feedback without action gradients");
    const auto *aw =
        weights_ ? actor_weights_block(id_, fb, num_critics_) : nullptr;
    if (weights_ && !aw)
      throw InvalidArgument(
          id_ + ": update: action gradients without the actor weights");
    // Fit every sample first (nothing is changed until all are valid).
    double k_sum = 0, k_min = std::numeric_limits<double>::infinity(),
           k_max = 0;
    double r_sum = 0, r_min = std::numeric_limits<double>::infinity(),
           r_max = 0, p_sum = 0;
    for (uint32_t i = 0; i < fb.size; ++i) {
      const VmfStats s = replay::vmf_fit(
          ag->gradients, num_critics_, fb.size, action_dim_, i,
          aw ? aw->weights + std::size_t(i) * num_critics_ : nullptr,
          scratch_.data());
      if (!std::isfinite(s.priority))
        throw NotFinite(id_ + ": update: priority of sample " +
                        std::to_string(i) + " is not finite");
      fresh_[i] = s.priority;
      k_sum += s.kappa;
      k_min = std::min(k_min, s.kappa);
      k_max = std::max(k_max, s.kappa);
      r_sum += s.r;
      r_min = std::min(r_min, s.r);
      r_max = std::max(r_max, s.r);
      p_sum += s.priority;
    }
    // The samples whose transition is still stored, in feedback order.
    uint32_t m = 0;
    for (uint32_t i = 0; i < fb.size; ++i) {
      if (!book_.current(fb.slot[i], fb.generation[i])) continue;
      batch_slot_[m] = fb.slot[i];
      batch_p_[m] = fresh_[i];
      ++m;
      max_seen_ = seen_ ? std::max(max_seen_, fresh_[i]) : fresh_[i];
      seen_ = true;
    }
    store_batch(m, batch_slot_.data(), batch_p_.data());
    const double n = fb.size;
    host_.metric("kappa_mean", k_sum / n);
    host_.metric("kappa_min", k_min);
    host_.metric("kappa_max", k_max);
    host_.metric("r_mean", r_sum / n);
    host_.metric("r_min", r_min);
    host_.metric("r_max", r_max);
    host_.metric("priority_mean", p_sum / n);
    if (book_.count() > 0) host_.metric("ess_frac", ess_fraction());
  }

 protected:
  /// Sets the priority p of a stored slot.
  virtual void store(uint64_t slot, double p) = 0;
  /// The same as store(slot[i], p[i]) for i = 0 .. n-1 in that order.
  virtual void store_batch(uint32_t n, const uint64_t *slot, const double *p) {
    for (uint32_t i = 0; i < n; ++i) store(slot[i], p[i]);
  }
  /// (Effective sample size of the current P) / N.
  virtual double ess_fraction() const = 0;

  double initial() const { return init_max_ && seen_ ? max_seen_ : 1.0; }

  void save_common(StateWriter &w) const {
    book_.save(w);
    w.value(max_seen_);
    w.value<uint8_t>(seen_ ? 1 : 0);
    w.value(rng_.state());
  }
  /// Reads what save_common wrote into the out-parameters (no change).
  void load_common(StateReader &r, SlotBook &book, double &max_seen, bool &seen,
                   Rng::State &rng) const {
    book.load(r);
    max_seen = r.value<double>();
    seen = r.value<uint8_t>() != 0;
    rng = r.value<Rng::State>();
    if (!std::isfinite(max_seen))
      throw IoError(id_ + ": state holds a bad maximum priority");
  }
  /// Reads a priority array saved by the derived class and checks it.
  std::vector<double> load_priorities(StateReader &r,
                                      const SlotBook &book) const {
    std::vector<double> p;
    r.vector(p, static_cast<std::int64_t>(setup_.capacity));
    for (uint64_t s = 0; s < p.size(); ++s)
      if (book.stored(s) && !(std::isfinite(p[s]) && p[s] > 0.0))
        throw IoError(id_ + ": state holds a bad priority at slot " +
                      std::to_string(s));
    return p;
  }

  std::string id_;
  vmfer_sampler_setup_t setup_;
  Host host_;
  bool init_max_;
  uint32_t batches_;
  uint32_t num_critics_ = 0, action_dim_ = 0;  // K and d of the gradients
  bool weights_ = false;  // the stream delivers the actor weights
  SlotBook book_;
  double max_seen_ = 1.0;  // largest p from feedback (valid when seen_)
  bool seen_ = false;
  Rng rng_;
  std::vector<double> scratch_;  // 2 d: vmf_fit's work space
  std::vector<double> fresh_;    // max_batch_size: p of each feedback sample
  std::vector<double> draws_;    // max_batch_size: sample()'s uniform draws
  // max_batch_size each: the stored slots of one update() and their p.
  std::vector<uint64_t> batch_slot_;
  std::vector<double> batch_p_;
};

// ---------------------------------------------------------------------------

class VmfUncertainty final : public VmfBase {
 public:
  static Descriptor descriptor() {
    return {"vmf-uncertainty",
            "vMFER (uncertainty)",
            "1.0.0",
            "von Mises-Fisher experience resampling, uncertainty variant "
            "(Zhu et al. 2024, Eq. 1): draws actor-update transitions with "
            "P(j) proportional to exp(R mu . x), where R and mu are the mean "
            "resultant length and direction of the K critics' unit action "
            "gradients and x the direction of the actor loss's gradient; "
            "sum-tree, O(log N). Needs an ensemble algorithm that reports "
            "per-critic action gradients.",
            common_params(),
            {VMFER_EXT_SAMPLER_REFRESH},
            {VMFER_FEEDBACK_ACTION_GRADIENTS}};
  }

  explicit VmfUncertainty(const SamplerContext &ctx)
      : VmfBase(ctx, "vmf-uncertainty"), sum_(setup_.capacity) {}

  void sample(uint32_t n, double, uint64_t *slot, float *weight) override {
    if (book_.count() == 0)
      throw InvalidState(id_ + ": sample: no transition has been inserted");
    const double total = sum_.total();
    // P(j) = p_j / sum p: u_i ~ U[0, sum p), slot i = the leaf holding u_i,
    // the descents in groups (find_many); at most a batch's worth at a
    // time.
    for (uint32_t done = 0; done < n;) {
      const uint32_t m = std::min<uint32_t>(n - done, uint32_t(draws_.size()));
      for (uint32_t i = 0; i < m; ++i) draws_[i] = rng_.uniform() * total;
      sum_.find_many(draws_.data(), m, slot + done);
      done += m;
    }
    std::fill(weight, weight + n, 1.0f);
  }

  void save(StateWriter &w) const override {
    w.begin(id_, 1);
    save_common(w);
    std::vector<double> p(setup_.capacity);
    for (uint64_t s = 0; s < p.size(); ++s) p[s] = sum_.get(s);
    w.vector(p);
  }

  void load(StateReader &r) override {
    r.expect(id_, 1);
    SlotBook book(setup_.capacity);
    double max_seen;
    bool seen;
    Rng::State rng;
    load_common(r, book, max_seen, seen, rng);
    std::vector<double> p = load_priorities(r, book);
    for (uint64_t s = 0; s < p.size(); ++s)
      if (!book.stored(s)) p[s] = 0.0;
    sum_.assign(p);
    book_ = std::move(book);
    max_seen_ = max_seen;
    seen_ = seen;
    rng_.set_state(rng);
  }

 protected:
  void store(uint64_t slot, double p) override { sum_.set(slot, p); }
  void store_batch(uint32_t n, const uint64_t *slot, const double *p) override {
    sum_.set_many(slot, p, n);
  }
  double ess_fraction() const override {
    const double t = sum_.total();
    return t * t / (static_cast<double>(book_.count()) * sum_.sum_squares());
  }

 private:
  SumTree sum_;  // p_j per slot, 0 for empty slots
};

// ---------------------------------------------------------------------------

class VmfRank final : public VmfBase {
 public:
  static Descriptor descriptor() {
    std::vector<Param> params = common_params();
    params.push_back(
        real("alpha", 1.0,
             "rank exponent: P(j) proportional to rank^-alpha (paper: 1)")
            .range(0.0, 10.0));
    return {"vmf-rank",
            "vMFER (rank)",
            "1.0.0",
            "von Mises-Fisher experience resampling, rank variant (Zhu et al. "
            "2024, Eq. 2): draws actor-update transitions with P(j) "
            "proportional to 1 / rank of exp(R mu . x) (rank 1 = most agreed "
            "gradient direction), through an order-statistic tree and an "
            "exact inverse CDF, O(log N) without re-sorting. Needs an "
            "ensemble algorithm that reports per-critic action gradients.",
            std::move(params),
            {VMFER_EXT_SAMPLER_REFRESH},
            {VMFER_FEEDBACK_ACTION_GRADIENTS}};
  }

  explicit VmfRank(const SamplerContext &ctx)
      : VmfBase(rank_context("vmf-rank", ctx), "vmf-rank"),
        tree_(setup_.capacity),
        cdf_(setup_.capacity, ctx.params.real("alpha")),
        ranks_(draws_.size()),
        batch_gen_(setup_.max_batch_size) {}

  void sample(uint32_t n, double, uint64_t *slot, float *weight) override {
    const uint64_t size = tree_.size();
    if (size == 0)
      throw InvalidState(id_ + ": sample: no transition has been inserted");
    // r ~ P(r) = r^-alpha / C(N), then the slot of rank r; the searches and
    // descents of a batch's worth at a time, their cache misses overlapped.
    for (uint32_t done = 0; done < n;) {
      const uint32_t m = std::min<uint32_t>(n - done, uint32_t(draws_.size()));
      for (uint32_t i = 0; i < m; ++i) draws_[i] = rng_.uniform();
      cdf_.draw_many(draws_.data(), m, size, ranks_.data());
      tree_.select_many(ranks_.data(), m, slot + done);
      done += m;
    }
    std::fill(weight, weight + n, 1.0f);
  }

  void save(StateWriter &w) const override {
    w.begin(id_, 1);
    save_common(w);
    std::vector<double> p(setup_.capacity, 0.0);
    for (uint64_t s = 0; s < p.size(); ++s)
      if (book_.stored(s)) p[s] = tree_.key(s);
    w.vector(p);
  }

  void load(StateReader &r) override {
    r.expect(id_, 1);
    SlotBook book(setup_.capacity);
    double max_seen;
    bool seen;
    Rng::State rng;
    load_common(r, book, max_seen, seen, rng);
    const std::vector<double> p = load_priorities(r, book);
    RankTree tree(setup_.capacity);
    for (uint64_t s = 0; s < p.size(); ++s)
      if (book.stored(s)) tree.set(s, p[s], book.generation(s));
    tree_ = std::move(tree);
    book_ = std::move(book);
    max_seen_ = max_seen;
    seen_ = seen;
    rng_.set_state(rng);
  }

 protected:
  void store(uint64_t slot, double p) override {
    // Ties among equal p are broken by a hash of (slot, generation).
    tree_.set(slot, p, book_.generation(slot));
  }
  void store_batch(uint32_t n, const uint64_t *slot, const double *p) override {
    // One batch re-key: the same order as store() for each in turn, with
    // the cache misses of the tree overlapped.
    for (uint32_t i = 0; i < n; ++i) batch_gen_[i] = book_.generation(slot[i]);
    tree_.set_many(slot, p, batch_gen_.data(), n);
  }
  double ess_fraction() const override {
    return cdf_.ess_fraction(tree_.size());
  }

 private:
  RankTree tree_;                    // stored slots ordered by p descending
  RankCdf cdf_;                      // C(r) = sum_{j<=r} j^-alpha
  std::vector<uint64_t> ranks_;      // as draws_: sample()'s ranks
  std::vector<uint64_t> batch_gen_;  // max_batch_size: store_batch's salts
};

}  // namespace

VMFER_PLUGIN_LIBRARY(VmfUncertainty, VmfRank)
