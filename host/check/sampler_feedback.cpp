// check/sampler_feedback.cpp -- what a sampler does with the feedback it
// declares: its kinds agree with the descriptor's needs, feedback about a
// stale generation is ignored (vmfer/sampler.h), and the importance weights
// stay in (0, 1] once feedback has made the priorities unequal. Both of the
// latter over seeded rounds of varied feedback, with current and stale
// slots, for every kind the sampler consumes.
#include <algorithm>
#include <cmath>

#include "check/sampler.hpp"

namespace vmfer::host::check {

namespace {

constexpr uint32_t K = SamplerCase::K, d = SamplerCase::d, n = SamplerCase::n;
/// Slots inserted before the rounds, and the rounds.
constexpr uint32_t kSlots = 32;
constexpr int kRounds = 12;

/// "a, b", "none" when empty.
std::string listed(const std::vector<std::string> &ids) {
  std::string out;
  for (const std::string &id : ids) out += (out.empty() ? "" : ", ") + id;
  return out.empty() ? "none" : out;
}

std::vector<std::string> needs_of(const Plugin &p) {
  std::vector<std::string> needs;
  for (uint32_t i = 0; i < p.desc->need_count; ++i)
    needs.emplace_back(p.desc->needs[i]);
  return needs;
}

/// The host refuses at create a kind the needs list and info() does not
/// consume (core/instances.cpp); here the other way round: a kind info()
/// consumes that the needs do not list must be one the sampler can be
/// created without.
void needs_agree(SamplerCase &c, const std::vector<std::string> &wanted) {
  c.suite.run(
      c.who +
          "the feedback it consumes agrees with the descriptor's "
          "needs",
      [&] {
        const std::vector<std::string> needs = needs_of(c.p);
        for (const std::string &kind : wanted) {
          if (std::count(needs.begin(), needs.end(), kind)) continue;
          std::vector<vmfer_feedback_source_t> others;
          for (const vmfer_feedback_source_t &s : c.sources)
            if (kind != s.kind) others.push_back(s);
          vmfer_sampler_setup_t setup = c.setup;
          setup.sources = others.data();
          setup.source_count = uint32_t(others.size());
          c.suite.call("create without " + kind);
          try {
            SamplerHandle without(c.p, c.params, setup, c.svc, "sampler");
          } catch (const std::exception &e) {
            throw std::runtime_error(
                "info() consumes " + kind +
                " and the sampler cannot be created without it (" + e.what() +
                "), but the descriptor's needs do not list it "
                "(descriptor needs: " +
                listed(needs) + "; info() feedback: " + listed(wanted) + ")");
          }
        }
      });
}

/// Feedback values of one entry, varied by the draws: the TD error over six
/// decades (sometimes 0), gradients of random directions and sizes, one
/// critic's weight or a mix, actions anywhere in [-1, 1].
struct Values {
  std::vector<float> td = std::vector<float>(n),
                     grads = std::vector<float>(std::size_t(K) * n * d),
                     weights = std::vector<float>(std::size_t(n) * K),
                     actions = std::vector<float>(std::size_t(n) * d);

  void vary(uint32_t i, Draw &draw) {
    const uint32_t r = draw.below(1000);
    td[i] = r < 100 ? 0.0f : float(std::pow(10.0, -3.0 + 6.0 * r / 1000.0));
    const double scale = std::pow(10.0, double(draw.below(5)) - 2.0);
    for (uint32_t k = 0; k < K; ++k)
      for (uint32_t j = 0; j < d; ++j)
        grads[(std::size_t(k) * n + i) * d + j] =
            float(scale * (double(draw.below(2001)) / 1000.0 - 1.0));
    const float w0 = draw.below(3) == 0 ? 1.0f : float(draw.below(11)) / 10;
    weights[std::size_t(i) * K] = w0;
    weights[std::size_t(i) * K + 1] = 1.0f - w0;
    for (uint32_t j = 0; j < d; ++j)
      actions[std::size_t(i) * d + j] =
          float(double(draw.below(2001)) / 1000.0 - 1.0);
  }
  /// Entry i of kind made other than the same entry of `same`: a large TD
  /// error for a small one, critics that disagree, the other critic's
  /// weight, the opposite action.
  void differ(uint32_t i, const Values &same, const std::string &kind) {
    if (kind == VMFER_FEEDBACK_TD_ERROR) {
      td[i] = same.td[i] < 1.0f ? 500.0f + same.td[i] : 1e-3f;
    } else if (kind == VMFER_FEEDBACK_ACTION_GRADIENTS) {
      for (uint32_t j = 0; j < d; ++j) {
        const float g = same.grads[std::size_t(i) * d + j] + 0.5f;
        grads[std::size_t(i) * d + j] = g;
        grads[(std::size_t(n) + i) * d + j] = -3.0f * g;  // critic 1 of K = 2
      }
    } else if (kind == VMFER_FEEDBACK_ACTOR_WEIGHTS) {
      weights[std::size_t(i) * K] = same.weights[std::size_t(i) * K + 1];
      weights[std::size_t(i) * K + 1] = same.weights[std::size_t(i) * K];
    } else {
      for (uint32_t j = 0; j < d; ++j)
        actions[std::size_t(i) * d + j] =
            -same.actions[std::size_t(i) * d + j] - 0.5f;
    }
  }
};

/// Two instances of the same setup and seed that get the same calls, but
/// for the values of entries about stale generations in the feedback of
/// one kind (none: the same feedback). Each round draws from both, makes
/// some of the drawn slots stale (overwritten since the draw, or an older
/// generation) and feeds both back.
struct FeedbackRounds {
  FeedbackRounds(SamplerCase &c, const std::vector<std::string> &wanted,
                 const std::string &kind, uint64_t seed);
  SamplerCase &c;
  const std::vector<std::string> &wanted;
  const std::string kind;  // whose stale entries differ, or ""
  SamplerHandle a, b;
  Draw draw;
  std::vector<uint64_t> generation = std::vector<uint64_t>(kSlots, 1);
  std::vector<uint64_t> xs = std::vector<uint64_t>(n),
                        ys = std::vector<uint64_t>(n),
                        gen = std::vector<uint64_t>(n);
  std::vector<float> xw = std::vector<float>(n), yw = std::vector<float>(n);
  Values va, vb;
  CheckFeedback fa, fb;

  /// Both draw: slots inserted, the same draws, and without a kind weights
  /// in (0, 1].
  void draw_both(int round);
  /// Which entries are stale, overwriting some of their slots in both.
  std::vector<bool> make_stale();
  void feed_back(int round);
};

FeedbackRounds::FeedbackRounds(SamplerCase &c_,
                               const std::vector<std::string> &wanted_,
                               const std::string &kind_, uint64_t seed)
    : c(c_),
      wanted(wanted_),
      kind(kind_),
      a(c_.p, c_.params, c_.setup, c_.svc, "sampler"),
      b(c_.p, c_.params, c_.setup, c_.svc, "sampler"),
      draw(seed) {
  std::vector<uint64_t> ins(kSlots);
  for (uint64_t i = 0; i < kSlots; ++i) ins[i] = i;
  c.suite.call("insert");
  EXPECT(a.raw()->insert(a.raw(), kSlots, ins.data(), generation.data()) ==
                 VMFER_OK &&
             b.raw()->insert(b.raw(), kSlots, ins.data(), generation.data()) ==
                 VMFER_OK,
         "insert failed");
}

void FeedbackRounds::draw_both(int round) {
  const vmfer_sampler_t *x = a.raw(), *y = b.raw();
  c.suite.call("sample");
  EXPECT(x->sample(x, n, 0.5, xs.data(), xw.data()) == VMFER_OK &&
             y->sample(y, n, 0.5, ys.data(), yw.data()) == VMFER_OK,
         "sample failed after " + std::to_string(round) +
             " rounds of feedback: " + err(x->last_error(x)));
  for (uint32_t i = 0; i < n; ++i) {
    EXPECT(xs[i] < kSlots,
           "sampled slot " + std::to_string(xs[i]) + " was never inserted");
    EXPECT(!kind.empty() || (xw[i] > 0 && xw[i] <= 1),
           "importance weight " + str(xw[i]) + " of slot " +
               std::to_string(xs[i]) + " after " + std::to_string(round) +
               " rounds of feedback is outside (0, 1]");
  }
  EXPECT(!kind.empty() || (xs == ys && xw == yw),
         "two instances of the same setup and seed draw differently after " +
             std::to_string(round) + " rounds of the same feedback");
  EXPECT(xs == ys && xw == yw,
         "after " + std::to_string(round) +
             " rounds of feedback that differ only in the " + kind +
             " values of entries about stale generations, the draws differ: "
             "feedback about a stale generation was applied (it must be "
             "ignored)");
}

std::vector<bool> FeedbackRounds::make_stale() {
  std::vector<bool> stale(n);
  std::vector<uint64_t> over, over_gen;
  for (uint32_t i = 0; i < n; ++i) {
    gen[i] = generation[xs[i]];  // the generation drawn
    stale[i] = draw.below(3) == 0;
    if (!stale[i]) continue;
    if (draw.below(2) == 0) {
      over.push_back(xs[i]);  // overwritten since the draw
      over_gen.push_back(++generation[xs[i]]);
    } else {
      gen[i] = generation[xs[i]] - 1;  // an older transition
    }
  }
  if (!over.empty()) {
    c.suite.call("insert of overwritten slots");
    EXPECT(a.raw()->insert(a.raw(), uint32_t(over.size()), over.data(),
                           over_gen.data()) == VMFER_OK &&
               b.raw()->insert(b.raw(), uint32_t(over.size()), over.data(),
                               over_gen.data()) == VMFER_OK,
           "insert of overwritten slots failed");
  }
  // An entry not made stale is about the slot's current generation, also
  // when another entry of the same slot overwrote it.
  for (uint32_t i = 0; i < n; ++i)
    if (!stale[i]) gen[i] = generation[xs[i]];
  return stale;
}

void FeedbackRounds::feed_back(int round) {
  const std::vector<bool> stale = make_stale();
  for (uint32_t i = 0; i < n; ++i) va.vary(i, draw);
  vb = va;
  if (!kind.empty())
    for (uint32_t i = 0; i < n; ++i)
      if (stale[i]) vb.differ(i, va, kind);
  const vmfer_feedback_t x =
      fa.make(wanted, n, xs.data(), gen.data(), K, d, va.td.data(),
              va.grads.data(), va.weights.data(), va.actions.data());
  const vmfer_feedback_t y =
      fb.make(wanted, n, xs.data(), gen.data(), K, d, vb.td.data(),
              vb.grads.data(), vb.weights.data(), vb.actions.data());
  c.suite.call("update");
  EXPECT(a.raw()->update(a.raw(), &x) == VMFER_OK &&
             b.raw()->update(b.raw(), &y) == VMFER_OK,
         "update with current and stale entries failed (round " +
             std::to_string(round) + "): " + err(a.raw()->last_error(a.raw())) +
             " " + err(b.raw()->last_error(b.raw())));
}

/// The rounds on a fresh pair, ending with a draw.
void run_rounds(SamplerCase &c, const std::vector<std::string> &wanted,
                const std::string &kind, uint64_t seed) {
  FeedbackRounds r(c, wanted, kind, seed);
  for (int round = 0; round < kRounds; ++round) {
    r.draw_both(round);
    r.feed_back(round);
  }
  r.draw_both(kRounds);
}

void stale_ignored(SamplerCase &c, const std::vector<std::string> &wanted) {
  c.suite.run(c.who +
                  "ignores feedback about stale generations (seeded "
                  "rounds)",
              [&] {
                if (wanted.empty()) throw Skip("consumes no feedback");
                for (std::size_t k = 0; k < wanted.size(); ++k)
                  run_rounds(c, wanted, wanted[k], 0x7374616c65 + k);
              });
}

void weights_after_feedback(SamplerCase &c,
                            const std::vector<std::string> &wanted) {
  c.suite.run(c.who +
                  "importance weights stay in (0, 1] after varied "
                  "feedback (seeded rounds)",
              [&] {
                if (wanted.empty()) throw Skip("consumes no feedback");
                run_rounds(c, wanted, "", 0x77656967687473);
              });
}

}  // namespace

void check_sampler_feedback(SamplerCase &c,
                            const std::vector<std::string> &wanted) {
  needs_agree(c, wanted);
  stale_ignored(c, wanted);
  weights_after_feedback(c, wanted);
}

}  // namespace vmfer::host::check
