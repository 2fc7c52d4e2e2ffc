// vmfer/sdk/replay/prioritised.hpp -- the base of a prioritised sampler: a
// priority per slot, drawn in proportion to it (SumIndex) or by its rank
// (RankIndex), with importance weights, generations, state save/load and
// the checks of every call. A sampler derived from it holds only its rule:
// the hook priorities(), which turns a feedback batch into one priority per
// sample, the priority a new transition enters with, and its metrics.
//
//   SumIndex:  P(i) = p_i / sum_j p_j                     (sum tree)
//              w_i  = (N P(i))^-beta / max_j (N P(j))^-beta = (p_min /
//              p_i)^beta
//   RankIndex: rank(i) = position of i by p descending (1 = largest)
//              P(i) = rank(i)^-alpha / sum_{r=1..N} r^-alpha
//              w_i  = (rank(i) / N)^(alpha beta)
//   beta = beta0 + (1 - beta0) progress    (beta_anneal; else beta0)
//
// Importance weights are 1 when beta0 = 0 and beta is not annealed (the
// vMF samplers); otherwise the sum index keeps a min tree for p_min.
// The weights go to the host with each batch (vmfer_batch_t::weight), and
// the algorithm multiplies each sample's loss by its weight: the shipped
// algorithms do so in the critic loss and train the actor on the plain
// mean.
//
// A call is checked whole before anything changes (slots.hpp), feedback
// about an overwritten transition (a stale generation) is ignored, and a
// refused load() leaves the state as it was. Draws are O(log N), and so is
// each priority change. per, per-rank, vmf-uncertainty and vmf-rank
// (plugins/samplers/) are such rules; docs/plugin-guide.md shows one of 20
// lines.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <vmfer/feedback.h>
#include <vmfer/sampler.h>

#include "../error.hpp"
#include "../rng.hpp"
#include "../sampler.hpp"
#include "../state.hpp"
#include "rank_tree.hpp"
#include "slots.hpp"
#include "sum_tree.hpp"

namespace vmfer::sdk::replay {

/// Where the priority array stands in a saved state.
enum class Layout {
  /// tag, slots, priorities, the largest priority seen (at least 1), beta,
  /// random generator: the state of per and per-rank 1.0.
  priorities_first,
  /// tag, slots, the largest priority seen, whether any was seen (a byte),
  /// random generator, priorities: the state of the vMF samplers 1.0.
  priorities_last
};

/// What a rule tells the base at construction, e.g. {"my-rule", 0.4, true}
/// for importance weights with beta annealed from 0.4.
struct Settings {
  std::string id;              ///< the plugin id: names errors, tags the state
  double beta0 = 0.0;          ///< importance-weight exponent at progress 0
  bool beta_anneal = false;    ///< beta from beta0 to 1 over the run
  double rank_alpha = 1.0;     ///< RankIndex: P(rank) ~ rank^-alpha
  bool zero_priority = false;  ///< a priority may be 0 (RankIndex keys)
  Layout layout = Layout::priorities_last;  ///< of the saved state
};

/// Proportional draws: a sum tree over the slots' priorities, and a min
/// tree for the largest importance weight when the weights are used.
class SumIndex {
 public:
  /// set_many() reads no generations.
  static constexpr bool kSalted = false;

  SumIndex(const vmfer_sampler_setup_t &setup, const Settings &, bool weighted)
      : sum_(setup.capacity),
        draws_(std::max<uint32_t>(1, setup.max_batch_size)) {
    if (weighted) min_.emplace(setup.capacity);
  }
  /// The context, unchanged (any capacity fits).
  template <class Context>
  static const Context &check(const char *, const Context &ctx) {
    return ctx;
  }

  void set(uint64_t slot, double p, uint64_t) {
    sum_.set(slot, p);
    if (min_) min_->set(slot, p);
  }
  /// set(slot[i], p[i]) for i = 0 .. n-1 in that order.
  void set_many(const uint64_t *slot, const double *p, const uint64_t *,
                uint32_t n) {
    sum_.set_many(slot, p, n);
    if (min_) min_->set_many(slot, p, n);
  }
  /// n draws into slot; weight (nullptr: none) gets (p_min / p_i)^beta.
  /// u_i ~ U[0, sum p), slot i = the leaf holding u_i; the descents of a
  /// batch's worth at a time (find_many).
  void sample(Rng &rng, uint32_t n, uint64_t *slot, float *weight,
              double beta) {
    const double total = sum_.total();
    const double p_min = min_ ? min_->min() : 0.0;
    for (uint32_t done = 0; done < n;) {
      const uint32_t m = std::min<uint32_t>(n - done, uint32_t(draws_.size()));
      for (uint32_t i = 0; i < m; ++i) draws_[i] = rng.uniform() * total;
      sum_.find_many(draws_.data(), m, slot + done);
      for (uint32_t i = 0; weight && i < m; ++i)
        weight[done + i] =
            clamp_weight(std::pow(p_min / sum_.get(slot[done + i]), beta));
      done += m;
    }
  }
  /// The priority of every slot (0 where none is stored).
  std::vector<double> priorities(const SlotBook &) const {
    std::vector<double> p(sum_.capacity());
    for (uint64_t s = 0; s < p.size(); ++s) p[s] = sum_.get(s);
    return p;
  }
  /// Sets every stored slot's priority from p (capacity entries).
  void assign(const SlotBook &book, std::vector<double> p) {
    std::vector<double> m(p.size(), MinTree::kEmpty);
    for (uint64_t s = 0; s < p.size(); ++s) {
      if (book.stored(s)) {
        m[s] = p[s];
      } else {
        p[s] = 0.0;
      }
    }
    sum_.assign(p);
    if (min_) min_->assign(m);
  }
  /// (Effective sample size of P) / N = (sum p)^2 / (N sum p^2).
  double ess_fraction(uint64_t count) const {
    const double t = sum_.total();
    return t * t / (static_cast<double>(count) * sum_.sum_squares());
  }
  /// sum_i p_i.
  double total() const { return sum_.total(); }

  /// A weight that rounds to 0 in float becomes the smallest float.
  static float clamp_weight(double w) {
    const float f = static_cast<float>(w);
    return f > 0.0f ? f : std::numeric_limits<float>::min();
  }

 private:
  SumTree sum_;                 // p_i per slot, 0 for empty slots
  std::optional<MinTree> min_;  // p_i per slot, +inf for empty slots
  std::vector<double> draws_;   // max_batch_size (at least 1): the u_i
};

/// Rank draws: an order-statistic tree of the stored slots by priority
/// descending (ties by a hash of slot and generation) and the exact
/// inverse CDF of P(rank).
class RankIndex {
 public:
  /// set_many() reads the generations: they salt the order of ties.
  static constexpr bool kSalted = true;

  RankIndex(const vmfer_sampler_setup_t &setup, const Settings &s, bool)
      : tree_(setup.capacity),
        cdf_(setup.capacity, s.rank_alpha),
        draws_(std::max<uint32_t>(1, setup.max_batch_size)),
        ranks_(draws_.size()) {}
  /// The context, once its capacity is known to fit the rank tree.
  template <class Context>
  static const Context &check(const char *who, const Context &ctx) {
    return rank_context(who, ctx);
  }

  void set(uint64_t slot, double p, uint64_t gen) { tree_.set(slot, p, gen); }
  /// set(slot[i], p[i], gen[i]) for i = 0 .. n-1 in that order, the cache
  /// misses of the tree overlapped.
  void set_many(const uint64_t *slot, const double *p, const uint64_t *gen,
                uint32_t n) {
    tree_.set_many(slot, p, gen, n);
  }
  /// n draws into slot; weight (nullptr: none) gets (rank / N)^(alpha
  /// beta). r ~ P(r), then the slot of rank r; the searches and descents of
  /// a batch's worth at a time.
  void sample(Rng &rng, uint32_t n, uint64_t *slot, float *weight,
              double beta) {
    const uint64_t size = tree_.size();
    const double exponent = cdf_.alpha() * beta;
    const double inv_n = 1.0 / static_cast<double>(size);
    for (uint32_t done = 0; done < n;) {
      const uint32_t m = std::min<uint32_t>(n - done, uint32_t(draws_.size()));
      for (uint32_t i = 0; i < m; ++i) draws_[i] = rng.uniform();
      cdf_.draw_many(draws_.data(), m, size, ranks_.data());
      tree_.select_many(ranks_.data(), m, slot + done);
      for (uint32_t i = 0; weight && i < m; ++i)
        weight[done + i] = SumIndex::clamp_weight(
            std::pow(static_cast<double>(ranks_[i]) * inv_n, exponent));
      done += m;
    }
  }
  /// The priority of every slot (0 where none is stored).
  std::vector<double> priorities(const SlotBook &book) const {
    std::vector<double> p(book.capacity(), 0.0);
    for (uint64_t s = 0; s < p.size(); ++s)
      if (book.stored(s)) p[s] = tree_.key(s);
    return p;
  }
  /// Rebuilds the tree from the stored slots' priorities p.
  void assign(const SlotBook &book, const std::vector<double> &p) {
    RankTree tree(book.capacity());
    for (uint64_t s = 0; s < p.size(); ++s)
      if (book.stored(s)) tree.set(s, p[s], book.generation(s));
    tree_ = std::move(tree);
  }
  /// (Effective sample size of P) / N, exact from the rank tables.
  double ess_fraction(uint64_t count) const { return cdf_.ess_fraction(count); }

 private:
  RankTree tree_;                // stored slots ordered by p descending
  RankCdf cdf_;                  // C(r) = sum_{j<=r} j^-alpha
  std::vector<double> draws_;    // max_batch_size (at least 1): the u_i
  std::vector<uint64_t> ranks_;  // as draws_: the ranks drawn
};

/// A prioritised sampler over Index (SumIndex or RankIndex). The rule
/// derives from it, overrides priorities() and initial_priority(), and
/// may override report(), feedback() and batches_per_actor_update().
template <class Index>
class Prioritised : public Sampler {
 public:
  Prioritised(const SamplerContext &ctx, Settings s)
      : settings_(std::move(s)),
        setup_(Index::check(settings_.id.c_str(), ctx).setup),
        host_(ctx.host),
        weighted_(settings_.beta_anneal || settings_.beta0 != 0.0),
        book_(setup_.capacity),
        index_(setup_, settings_, weighted_),
        beta_(settings_.beta0),
        rng_(setup_.seed),
        fresh_(setup_.max_batch_size),
        batch_slot_(setup_.max_batch_size),
        batch_p_(setup_.max_batch_size),
        batch_gen_(Index::kSalted ? setup_.max_batch_size : 0) {
    setup_.sources = nullptr;  // valid only during create
    setup_.source_count = 0;
  }

  void insert(uint32_t n, const uint64_t *slot, const uint64_t *gen) final {
    check_insert(settings_.id, n, slot, setup_.capacity);
    const double p0 = initial_priority();
    for (uint32_t i = 0; i < n; ++i) {
      book_.insert(slot[i], gen[i]);
      index_.set(slot[i], p0, gen[i]);
    }
  }

  void sample(uint32_t n, double progress, uint64_t *slot,
              float *weight) final {
    if (book_.count() == 0)
      throw InvalidState(settings_.id +
                         ": sample: no transition has been inserted");
    const double beta0 = settings_.beta0;
    if (weighted_)
      beta_ = settings_.beta_anneal
                  ? beta0 + (1.0 - beta0) * std::clamp(progress, 0.0, 1.0)
                  : beta0;
    index_.sample(rng_, n, slot, weighted_ ? weight : nullptr, beta_);
    if (!weighted_) std::fill(weight, weight + n, 1.0f);
  }

  void update(const vmfer_feedback_t &fb) final {
    check_feedback(settings_.id, fb, setup_.capacity, setup_.max_batch_size);
    priorities(fb, fresh_.data());  // every p first: nothing changes yet
    // Every p checked, and the samples whose transition is still stored
    // gathered in feedback order, before anything changes.
    uint32_t m = 0;
    double max_seen = max_seen_;
    bool seen = seen_, valid = true;
    const double low = settings_.zero_priority ? 0.0 : kSmallest;
    for (uint32_t i = 0; i < fb.size; ++i) {
      const double p = fresh_[i];
      valid &= (p >= low) & (p < kInfinity);  // false for NaN too
      if (!book_.current(fb.slot[i], fb.generation[i])) continue;
      batch_slot_[m] = fb.slot[i];
      batch_p_[m] = p;
      if (Index::kSalted) batch_gen_[m] = fb.generation[i];
      ++m;
      max_seen = seen ? std::max(max_seen, p) : p;
      seen = true;
    }
    if (!valid) refuse_priorities(fb.size);
    max_seen_ = max_seen;
    seen_ = seen;
    index_.set_many(batch_slot_.data(), batch_p_.data(), batch_gen_.data(), m);
    report(fb);
  }

  void save(StateWriter &w) const final {
    const bool first = settings_.layout == Layout::priorities_first;
    w.begin(settings_.id, 1);
    book_.save(w);
    if (first) {
      w.vector(index_.priorities(book_));
      w.value(std::max(1.0, largest_seen()));
      w.value(beta_);
    } else {
      w.value(max_seen_);
      w.value<uint8_t>(seen_ ? 1 : 0);
    }
    w.value(rng_.state());
    if (!first) w.vector(index_.priorities(book_));
  }

  void load(StateReader &r) final {
    const bool first = settings_.layout == Layout::priorities_first;
    r.expect(settings_.id, 1);
    SlotBook book(setup_.capacity);
    book.load(r);
    std::vector<double> p;
    if (first) p = read_priorities(r, book);
    const auto max_seen = r.value<double>();
    const bool seen = first || r.value<uint8_t>() != 0;
    const double beta = first ? r.value<double>() : beta_;
    const auto rng = r.value<Rng::State>();
    if (!(std::isfinite(max_seen) && max_seen > 0.0))
      throw IoError(settings_.id + ": state holds a bad maximum priority");
    if (!first) p = read_priorities(r, book);
    index_.assign(book, std::move(p));
    book_ = std::move(book);
    max_seen_ = max_seen;
    seen_ = seen;
    beta_ = beta;
    rng_.set_state(rng);
  }

 protected:
  /// The hook: p[i] for each sample i < fb.size of fb (already checked by
  /// check_feedback), finite and > 0 (>= 0 with zero_priority). Throws
  /// before changing anything the rule keeps. The p[i] of stale samples
  /// (current() false) are dropped by the base.
  virtual void priorities(const vmfer_feedback_t &fb, double *p) = 0;
  /// The priority a new (or overwritten) transition enters with.
  virtual double initial_priority() const = 0;
  /// Called after each update() has stored its priorities: metrics.
  virtual void report(const vmfer_feedback_t &) {}

  /// True when sample i of fb is about the transition its slot holds now:
  /// the base stores only those, and a rule that pools samples (a mean over
  /// the batch) pools only those, since stale feedback must change nothing.
  bool current(const vmfer_feedback_t &fb, uint32_t i) const {
    return book_.current(fb.slot[i], fb.generation[i]);
  }
  /// The largest priority stored from feedback so far, 1 before any.
  double largest_seen() const { return seen_ ? max_seen_ : 1.0; }
  /// beta of the last sample() (beta0 before the first).
  double beta() const { return beta_; }
  const Settings &settings() const { return settings_; }
  const vmfer_sampler_setup_t &setup() const { return setup_; }
  const Host &host() const { return host_; }
  const SlotBook &book() const { return book_; }
  const Index &index() const { return index_; }

 private:
  static constexpr double kInfinity = std::numeric_limits<double>::infinity();
  static constexpr double kSmallest = std::numeric_limits<double>::denorm_min();

  /// The error for the first of fresh_[0 .. n) that is not finite, or not
  /// > 0 (>= 0 with zero_priority). Out of line, so that the loop that
  /// checks them stays small.
#if defined(__GNUC__) || defined(__clang__)
  __attribute__((noinline, cold))
#endif
  void
  refuse_priorities(uint32_t n) const {
    for (uint32_t i = 0; i < n; ++i) {
      const double p = fresh_[i];
      const std::string which =
          settings_.id + ": update: priority of sample " + std::to_string(i);
      if (!std::isfinite(p)) throw NotFinite(which + " is not finite");
      if (settings_.zero_priority ? p < 0.0 : !(p > 0.0))
        throw InvalidArgument(
            which + " is " + std::to_string(p) +
            (settings_.zero_priority ? ", below 0" : ", not above 0"));
    }
  }
  /// A saved priority array: every stored slot's value finite and > 0 (or
  /// >= 0 with zero_priority); the others are ignored.
  std::vector<double> read_priorities(StateReader &r,
                                      const SlotBook &book) const {
    std::vector<double> v;
    r.vector(v, static_cast<std::int64_t>(setup_.capacity));
    for (uint64_t s = 0; s < v.size(); ++s)
      if (book.stored(s) &&
          !(std::isfinite(v[s]) &&
            (settings_.zero_priority ? v[s] >= 0.0 : v[s] > 0.0)))
        throw IoError(settings_.id + ": state holds a bad priority at slot " +
                      std::to_string(s));
    return v;
  }

  Settings settings_;
  vmfer_sampler_setup_t setup_;
  Host host_;
  bool weighted_;  // importance weights other than 1
  SlotBook book_;
  Index index_;
  double max_seen_ = 1.0;  // largest p from feedback (valid when seen_)
  bool seen_ = false;
  double beta_;  // beta of the last sample()
  Rng rng_;
  std::vector<double> fresh_;  // max_batch_size: p of each feedback sample
  // max_batch_size each: the current samples of one update(): slot, p,
  // generation.
  std::vector<uint64_t> batch_slot_;
  std::vector<double> batch_p_;
  std::vector<uint64_t> batch_gen_;  // with Index::kSalted only
};

}  // namespace vmfer::sdk::replay
