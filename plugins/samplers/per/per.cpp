// per, per-rank: prioritised experience replay (Schaul, Quan, Antonoglou and
// Silver, "Prioritized Experience Replay", ICLR 2016), driven by the critic's
// absolute TD errors |delta_i| (VMFER_FEEDBACK_TD_ERROR).
//
// Proportional variant ("per"):
//   p_i  = (|delta_i| + eps)^alpha                          (Sec. 3.3)
//   P(i) = p_i / sum_j p_j                                  (Eq. 1)
// Rank variant ("per-rank"):
//   rank(i) = position of i when the buffer is sorted by |delta| descending
//   P(i) = rank(i)^-alpha / sum_{r=1..N} r^-alpha
// Importance-sampling weights, normalised by the largest weight in the
// buffer (Sec. 3.4):
//   w_i = (N P(i))^-beta / max_j (N P(j))^-beta
//       = (p_min / p_i)^beta                      proportional
//       = (rank(i) / N)^(alpha beta)              rank (max w at rank N)
// beta(progress) = beta0 + (1 - beta0) progress, annealed to 1 at the end of
// the run (beta_anneal = false keeps beta0 fixed, as the vMFER reference
// code does with beta = 0.6).
//
// New transitions get the largest priority seen so far, and at least 1 (as
// in the OpenAI baselines implementation), so each is likely to be replayed
// soon (Alg. 1, line 6).
// A slot the ring buffer overwrites starts again from that value; feedback
// for an older generation of a slot is ignored.
//
// Structures: a sum-tree and a min-tree (O(log N) per draw and per update)
// for "per"; an order-statistic B+tree plus an exact inverse-CDF table for
// "per-rank" (O(log N), no re-sorting). See vmfer/sdk/replay/.
#include <vmfer/sdk/replay/rank_tree.hpp>
#include <vmfer/sdk/replay/slots.hpp>
#include <vmfer/sdk/replay/sum_tree.hpp>
#include <vmfer/sdk/vmfer.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace {

using namespace vmfer::sdk;
using replay::check_feedback;
using replay::require_source;
using replay::td_error_block;

/// Where TD errors come from, for the message of a stream without them.
const char *const kTdAdvice =
    "the host makes TD errors on the critic stream only; select it as "
    "critic_sampler.plugin";
using replay::check_insert;
using replay::MinTree;
using replay::rank_context;
using replay::RankCdf;
using replay::RankTree;
using replay::SlotBook;
using replay::SumTree;

/// beta annealed linearly from beta0 at progress 0 to 1 at progress 1.
double annealed_beta(double beta0, bool anneal, double progress) {
  if (!anneal) return beta0;
  progress = std::clamp(progress, 0.0, 1.0);
  return beta0 + (1.0 - beta0) * progress;
}

/// Reads a saved priority array: stored slots must hold a finite value,
/// > 0 when `positive` (proportional priorities) else >= 0 (|td| keys);
/// other slots are ignored.
std::vector<double> read_priorities(StateReader &r, const SlotBook &book,
                                    const char *who, bool positive) {
  std::vector<double> v;
  r.vector(v, static_cast<std::int64_t>(book.capacity()));
  for (std::uint64_t s = 0; s < v.size(); ++s)
    if (book.stored(s) &&
        !(std::isfinite(v[s]) && (positive ? v[s] > 0.0 : v[s] >= 0.0)))
      throw IoError(std::string(who) + ": state holds a bad priority at slot " +
                    std::to_string(s));
  return v;
}

// ---------------------------------------------------------------------------

class Per final : public Sampler {
 public:
  static Descriptor descriptor() {
    return {"per",
            "Prioritised replay (proportional)",
            "1.0.0",
            "Proportional prioritised experience replay (Schaul et al. 2016): "
            "P(i) proportional to (|td_error| + eps)^alpha through a sum-tree, "
            "importance weights (N P(i))^-beta normalised by the buffer's "
            "largest weight, beta annealed from beta0 to 1 over the run, new "
            "transitions at the largest priority seen.",
            {real("alpha", 0.6, "priority exponent alpha (0 = uniform)")
                 .range(0.0, 10.0),
             real("beta0", 0.4,
                  "importance-sampling exponent beta at the start of the run")
                 .range(0.0, 1.0),
             boolean("beta_anneal", true,
                     "anneal beta linearly from beta0 to 1 over the run; "
                     "false keeps beta0"),
             real("eps", 1e-6,
                  "added to |td_error| so no transition has zero priority")
                 .range(1e-12, 1.0)},
            {},
            {VMFER_FEEDBACK_TD_ERROR}};
  }

  explicit Per(const SamplerContext &ctx)
      : setup_(ctx.setup),
        host_(ctx.host),
        alpha_(ctx.params.real("alpha")),
        beta0_(ctx.params.real("beta0")),
        anneal_(ctx.params.boolean("beta_anneal")),
        eps_(ctx.params.real("eps")),
        book_(setup_.capacity),
        sum_(setup_.capacity),
        min_(setup_.capacity),
        beta_(beta0_),
        rng_(setup_.seed),
        fresh_(setup_.max_batch_size),
        slots_(setup_.max_batch_size),
        draws_(std::max<uint32_t>(1, setup_.max_batch_size)) {
    require_source("per", ctx.setup, VMFER_FEEDBACK_TD_ERROR, kTdAdvice);
    setup_.sources = nullptr;  // valid only during create
    setup_.source_count = 0;
  }

  std::vector<std::string> feedback() const override {
    return {VMFER_FEEDBACK_TD_ERROR};
  }

  void insert(uint32_t n, const uint64_t *slot, const uint64_t *gen) override {
    check_insert("per", n, slot, setup_.capacity);
    for (uint32_t i = 0; i < n; ++i) {
      book_.insert(slot[i], gen[i]);
      set(slot[i], max_priority_);
    }
  }

  void sample(uint32_t n, double progress, uint64_t *slot,
              float *weight) override {
    if (book_.count() == 0)
      throw InvalidState("per: sample: no transition has been inserted");
    beta_ = annealed_beta(beta0_, anneal_, progress);
    const double total = sum_.total();
    const double p_min = min_.min();
    // The draws first, then their descents together (find_many), at most a
    // batch's worth at a time.
    for (uint32_t done = 0; done < n;) {
      const uint32_t m = std::min<uint32_t>(n - done, uint32_t(draws_.size()));
      for (uint32_t i = 0; i < m; ++i) draws_[i] = rng_.uniform() * total;
      sum_.find_many(draws_.data(), m, slot + done);
      done += m;
    }
    for (uint32_t i = 0; i < n; ++i) {
      // w_i = (N P(i))^-beta / max_j (N P(j))^-beta = (p_min / p_i)^beta.
      weight[i] =
          static_cast<float>(std::pow(p_min / sum_.get(slot[i]), beta_));
      if (!(weight[i] > 0.0f)) weight[i] = std::numeric_limits<float>::min();
    }
  }

  void update(const vmfer_feedback_t &fb) override {
    check_feedback("per", fb, setup_.capacity, setup_.max_batch_size);
    const vmfer_feedback_td_error_t *td = td_error_block("per", fb);
    if (!td) throw InvalidArgument("per: update: feedback without TD errors");
    // p_i = (|delta_i| + eps)^alpha, all computed and checked before any
    // change (a huge |delta| with a large alpha overflows).
    for (uint32_t i = 0; i < fb.size; ++i) {
      fresh_[i] = std::pow(std::fabs(td->abs_error[i]) + eps_, alpha_);
      if (!std::isfinite(fresh_[i]))
        throw NotFinite("per: update: priority (|td_error[" +
                        std::to_string(i) + "]| + eps)^alpha overflows");
    }
    // The slots still holding the transition the feedback is about, in
    // order, then both trees at once (set_many: as set() in turn).
    uint32_t m = 0;
    for (uint32_t i = 0; i < fb.size; ++i) {
      if (!book_.current(fb.slot[i], fb.generation[i])) continue;
      slots_[m] = fb.slot[i];
      fresh_[m++] = fresh_[i];
      max_priority_ = std::max(max_priority_, fresh_[i]);
    }
    sum_.set_many(slots_.data(), fresh_.data(), m);
    min_.set_many(slots_.data(), fresh_.data(), m);
    if (book_.count() == 0) return;
    const double n = static_cast<double>(book_.count());
    const double total = sum_.total();
    host_.metric("beta", beta_);
    host_.metric("priority_mean", total / n);
    host_.metric("priority_max", max_priority_);
    host_.metric("ess_frac", total * total / (n * sum_.sum_squares()));
  }

  void save(StateWriter &w) const override {
    w.begin("per", 1);
    book_.save(w);
    std::vector<double> p(setup_.capacity);
    for (uint64_t s = 0; s < p.size(); ++s) p[s] = sum_.get(s);
    w.vector(p);
    w.value(max_priority_);
    w.value(beta_);
    w.value(rng_.state());
  }

  void load(StateReader &r) override {
    r.expect("per", 1);
    SlotBook book(setup_.capacity);
    book.load(r);
    std::vector<double> p = read_priorities(r, book, "per", true);
    const auto max_p = r.value<double>();
    const auto beta = r.value<double>();
    const auto rng = r.value<Rng::State>();
    if (!(std::isfinite(max_p) && max_p > 0.0))
      throw IoError("per: state holds a bad maximum priority");
    std::vector<double> m(setup_.capacity, MinTree::kEmpty);
    for (uint64_t s = 0; s < p.size(); ++s) {
      if (book.stored(s)) {
        m[s] = p[s];
      } else {
        p[s] = 0.0;
      }
    }
    sum_.assign(p);
    min_.assign(m);
    book_ = std::move(book);
    max_priority_ = max_p;
    beta_ = beta;
    rng_.set_state(rng);
  }

 private:
  void set(uint64_t slot, double p) {
    sum_.set(slot, p);
    min_.set(slot, p);
  }

  vmfer_sampler_setup_t setup_;
  Host host_;
  double alpha_, beta0_;
  bool anneal_;
  double eps_;
  SlotBook book_;
  SumTree sum_;  // p_i per slot (0 for empty slots)
  MinTree min_;  // p_i per slot (+inf for empty slots)
  double max_priority_ = 1.0;
  double beta_;  // beta of the last sample(), reported as a metric
  Rng rng_;
  std::vector<double> fresh_;    // max_batch_size: p of each feedback sample
  std::vector<uint64_t> slots_;  // max_batch_size: update()'s current slots
  std::vector<double> draws_;    // max_batch_size: sample()'s uniform draws
};

// ---------------------------------------------------------------------------

class PerRank final : public Sampler {
 public:
  static Descriptor descriptor() {
    return {"per-rank",
            "Prioritised replay (rank-based)",
            "1.0.0",
            "Rank-based prioritised experience replay (Schaul et al. 2016): "
            "P(i) proportional to rank(i)^-alpha with rank 1 the largest "
            "|td_error|, through an order-statistic tree (no re-sorting) and "
            "an exact inverse CDF; importance weights (rank/N)^(alpha beta), "
            "beta annealed from beta0 to 1, new transitions at the largest "
            "|td_error| seen.",
            {real("alpha", 0.7, "rank exponent alpha (0 = uniform)")
                 .range(0.0, 10.0),
             real("beta0", 0.5,
                  "importance-sampling exponent beta at the start of the run")
                 .range(0.0, 1.0),
             boolean("beta_anneal", true,
                     "anneal beta linearly from beta0 to 1 over the run; "
                     "false keeps beta0")},
            {},
            {VMFER_FEEDBACK_TD_ERROR}};
  }

  explicit PerRank(const SamplerContext &ctx)
      : setup_(rank_context("per-rank", ctx).setup),
        host_(ctx.host),
        alpha_(ctx.params.real("alpha")),
        beta0_(ctx.params.real("beta0")),
        anneal_(ctx.params.boolean("beta_anneal")),
        book_(setup_.capacity),
        tree_(setup_.capacity),
        cdf_(setup_.capacity, alpha_),
        beta_(beta0_),
        rng_(setup_.seed),
        draws_(std::max<uint32_t>(1, setup_.max_batch_size)),
        ranks_(draws_.size()),
        batch_slot_(setup_.max_batch_size),
        batch_key_(setup_.max_batch_size),
        batch_gen_(setup_.max_batch_size) {
    require_source("per-rank", ctx.setup, VMFER_FEEDBACK_TD_ERROR, kTdAdvice);
    setup_.sources = nullptr;  // valid only during create
    setup_.source_count = 0;
  }

  std::vector<std::string> feedback() const override {
    return {VMFER_FEEDBACK_TD_ERROR};
  }

  void insert(uint32_t n, const uint64_t *slot, const uint64_t *gen) override {
    check_insert("per-rank", n, slot, setup_.capacity);
    for (uint32_t i = 0; i < n; ++i) {
      book_.insert(slot[i], gen[i]);
      tree_.set(slot[i], max_key_, gen[i]);
    }
  }

  void sample(uint32_t n, double progress, uint64_t *slot,
              float *weight) override {
    const uint64_t size = tree_.size();
    if (size == 0)
      throw InvalidState("per-rank: sample: no transition has been inserted");
    beta_ = annealed_beta(beta0_, anneal_, progress);
    const double exponent = alpha_ * beta_;
    const double inv_n = 1.0 / static_cast<double>(size);
    // P(r) ~ r^-alpha, then the slots of the ranks: a batch's worth of
    // searches and descents at a time, their cache misses overlapped.
    for (uint32_t done = 0; done < n;) {
      const uint32_t m = std::min<uint32_t>(n - done, uint32_t(draws_.size()));
      for (uint32_t i = 0; i < m; ++i) draws_[i] = rng_.uniform();
      cdf_.draw_many(draws_.data(), m, size, ranks_.data());
      tree_.select_many(ranks_.data(), m, slot + done);
      for (uint32_t i = 0; i < m; ++i) {
        // w_i = (N P(i))^-beta / max_j (N P(j))^-beta
        //     = (rank / N)^(alpha beta)
        float &w = weight[done + i];
        w = static_cast<float>(
            std::pow(static_cast<double>(ranks_[i]) * inv_n, exponent));
        if (!(w > 0.0f)) w = std::numeric_limits<float>::min();
      }
      done += m;
    }
  }

  void update(const vmfer_feedback_t &fb) override {
    check_feedback("per-rank", fb, setup_.capacity, setup_.max_batch_size);
    const vmfer_feedback_td_error_t *td = td_error_block("per-rank", fb);
    if (!td)
      throw InvalidArgument("per-rank: update: feedback without TD errors");
    // The samples whose transition is still stored, re-keyed in one batch
    // (the same order as one set() each, with the cache misses overlapped).
    uint32_t m = 0;
    for (uint32_t i = 0; i < fb.size; ++i) {
      if (!book_.current(fb.slot[i], fb.generation[i])) continue;
      const double key = std::fabs(td->abs_error[i]);  // sort key |delta_i|
      batch_slot_[m] = fb.slot[i];
      batch_key_[m] = key;
      batch_gen_[m] = fb.generation[i];
      ++m;
      max_key_ = std::max(max_key_, key);
    }
    tree_.set_many(batch_slot_.data(), batch_key_.data(), batch_gen_.data(), m);
    if (tree_.size() == 0) return;
    host_.metric("beta", beta_);
    host_.metric("ess_frac", cdf_.ess_fraction(tree_.size()));
  }

  void save(StateWriter &w) const override {
    w.begin("per-rank", 1);
    book_.save(w);
    std::vector<double> k(setup_.capacity, 0.0);
    for (uint64_t s = 0; s < k.size(); ++s)
      if (book_.stored(s)) k[s] = tree_.key(s);
    w.vector(k);
    w.value(max_key_);
    w.value(beta_);
    w.value(rng_.state());
  }

  void load(StateReader &r) override {
    r.expect("per-rank", 1);
    SlotBook book(setup_.capacity);
    book.load(r);
    const std::vector<double> k = read_priorities(r, book, "per-rank", false);
    const auto max_key = r.value<double>();
    const auto beta = r.value<double>();
    const auto rng = r.value<Rng::State>();
    if (!std::isfinite(max_key))
      throw IoError("per-rank: state holds a bad maximum |td_error|");
    RankTree tree(setup_.capacity);
    for (uint64_t s = 0; s < k.size(); ++s)
      if (book.stored(s)) tree.set(s, k[s], book.generation(s));
    tree_ = std::move(tree);
    book_ = std::move(book);
    max_key_ = max_key;
    beta_ = beta;
    rng_.set_state(rng);
  }

 private:
  vmfer_sampler_setup_t setup_;
  Host host_;
  double alpha_, beta0_;
  bool anneal_;
  SlotBook book_;
  RankTree tree_;  // stored slots ordered by |delta| descending
  RankCdf cdf_;    // C(r) = sum_{j<=r} j^-alpha
  double max_key_ = 1.0;
  double beta_;
  Rng rng_;
  // max_batch_size (at least 1) each: sample()'s uniform draws and ranks.
  std::vector<double> draws_;
  std::vector<uint64_t> ranks_;
  // max_batch_size each: the slots, keys and generations of one update().
  std::vector<uint64_t> batch_slot_;
  std::vector<double> batch_key_;
  std::vector<uint64_t> batch_gen_;
};

}  // namespace

VMFER_PLUGIN_LIBRARY(Per, PerRank)
