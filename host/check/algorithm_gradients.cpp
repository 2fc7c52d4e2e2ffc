// check/algorithm_gradients.cpp -- the critic values
// (vmfer/ext/critic-values.h) are read-only and repeat exactly, and the
// action gradients an algorithm reports match the central differences of
// its critic values, rechecked at smaller steps where ReLU kinks make a
// difference meaningless.
#include <algorithm>
#include <cmath>
#include <limits>

#include "check/algorithm.hpp"

namespace vmfer::host::check {

namespace {

/// Tolerance of an action gradient against the central difference of the
/// critic values: relative, and absolute for small gradients.
constexpr double kGradientTolerance = 2e-2;
constexpr double kGradientMargin = 2e-3;

/// The steps of the central differences: the first for the whole batch,
/// the smaller ones for the entries rechecked.
constexpr float kSteps[] = {1e-3f, 1e-3f / 4, 1e-3f / 16};
constexpr std::size_t kStepCount = sizeof kSteps / sizeof kSteps[0];

/// Q_k(s_i, a_i) for the batch's observations and the given actions.
std::vector<float> q_values(Suite &suite, const vmfer_algorithm_t *x,
                            const vmfer_algorithm_critic_values_t *cv,
                            const vmfer_batch_t &batch, uint32_t K,
                            const std::vector<float> &a) {
  const uint32_t n = batch.size;
  std::vector<float> q(std::size_t(K) * n,
                       std::numeric_limits<float>::quiet_NaN());
  suite.call("q_values");
  const int32_t st = cv->q_values(x, n, batch.obs, a.data(), q.data());
  EXPECT(st == VMFER_OK, std::string("q_values failed (") + status_name(st) +
                             "): " + err(x->last_error(x)));
  EXPECT(finite(q), "q_values left values unwritten or wrote non-finite ones");
  return q;
}

const vmfer_algorithm_critic_values_t *critic_values(
    const vmfer_algorithm_t *x) {
  return static_cast<const vmfer_algorithm_critic_values_t *>(
      x->get_extension(x, VMFER_EXT_ALGORITHM_CRITIC_VALUES));
}

void critic_values_read_only(AlgorithmCase &c, AlgorithmHandle &alg) {
  c.suite.run(c.who + "critic values are read-only and repeat exactly", [&] {
    const vmfer_algorithm_t *x = alg.raw();
    const auto *cv = critic_values(x);
    const vmfer_batch_t &batch = c.batch;
    const uint32_t n = batch.size, d = batch.action_dim;
    const uint32_t K = alg.info().num_critics;
    if (!cv) throw Skip("no critic-values extension");
    EXPECT(cv->q_values != nullptr,
           "the critic-values extension has a NULL q_values");
    const std::vector<float> a(batch.action, batch.action + std::size_t(n) * d);
    EXPECT(q_values(c.suite, x, cv, batch, K, a) ==
               q_values(c.suite, x, cv, batch, K, a),
           "two calls on the same input differ");
    // The same TD errors and exploring actions follow with or without it.
    const auto state = saved_or_skip(x, "only repeatability checked");
    auto after = [&](bool with_values) {
      load_state(x, state);
      if (with_values) q_values(c.suite, x, cv, batch, K, a);
      std::vector<float> td(n), acts(std::size_t(n) * d);
      EXPECT(x->update_critic(x, &batch, td.data()) == VMFER_OK,
             "update_critic failed: " + err(x->last_error(x)));
      EXPECT(x->act(x, n, batch.obs, 0, acts.data()) == VMFER_OK, "act failed");
      td.insert(td.end(), acts.begin(), acts.end());
      return td;
    };
    const auto plain = after(false);
    EXPECT(after(true) == plain,
           "the TD errors and actions after q_values differ from those "
           "without: q_values changed the state");
    load_state(x, state);
  });
}

/// One entry's quotients at one step, from Q at a + hu, a and a - hd (the
/// steps as the floats hold them). A float q is rounded by up to |q| 2^-24
/// (6e-8), and a network's arithmetic adds some more: the tolerances allow
/// 4 such roundings of each value, divided by the step, which matters at
/// the smaller steps.
struct Quotients {
  float step;
  double fwd, bwd, central, rounding;
  bool agree;
};

Quotients quotients(float step, double qu, double q, double qd, double hu,
                    double hd) {
  constexpr double kRounding = 4 * 0x1p-24;
  const double ru = kRounding * std::fabs(qu), r = kRounding * std::fabs(q),
               rd = kRounding * std::fabs(qd);
  Quotients f{step,
              (qu - q) / hu,
              (q - qd) / hd,
              (qu - qd) / (hu + hd),
              (ru + rd) / (hu + hd),
              false};
  f.agree = std::fabs(f.fwd - f.bwd) <=
            0.02 * std::fabs(f.fwd) + 1e-3 + (ru + r) / hu + (r + rd) / hd;
  return f;
}

bool matches(double got, const Quotients &f) {
  return f.agree && std::fabs(got - f.central) <=
                        std::max(kGradientMargin,
                                 kGradientTolerance * std::fabs(f.central)) +
                            f.rounding;
}

std::string entry(uint32_t k, uint32_t i, uint32_t j, double got) {
  return "critic " + std::to_string(k) + ", sample " + std::to_string(i) +
         ", action " + std::to_string(j) + ": the gradient is " +
         str(float(got)) + ", the central difference of q_values ";
}

/// "c at step h, c' at step h' and c'' at step h''", with the one-sided
/// quotients of the steps where they disagree.
std::string at_steps(const std::vector<Quotients> &tried) {
  std::string out;
  for (std::size_t s = 0; s < tried.size(); ++s) {
    const Quotients &t = tried[s];
    out += (s == 0                  ? ""
            : s + 1 == tried.size() ? " and "
                                    : ", ") +
           str(float(t.central)) + " at step " + str(t.step);
    if (!t.agree)
      out += " (forward " + str(float(t.fwd)) + " and backward " +
             str(float(t.bwd)) + " disagree)";
  }
  return out;
}

/// The gradients and their actions from one compute(), the critic values
/// around them, and the counts of the entries compared.
struct GradientCheck {
  Suite &suite;
  const vmfer_algorithm_t *x;
  const vmfer_algorithm_critic_values_t *cv;
  const vmfer_batch_t &batch;
  uint32_t K, n, d;
  std::vector<float> g, a, mid;
  uint32_t skipped = 0, compared = 0, rechecked = 0;

  std::vector<float> q(const std::vector<float> &actions) const {
    return q_values(suite, x, cv, batch, K, actions);
  }
  void coordinate(uint32_t j);
  void sample(uint32_t i, uint32_t j, const std::vector<float> &qu,
              const std::vector<float> &qd, const std::vector<float> &up,
              const std::vector<float> &down);
};

/// Q at the smaller steps with only a_ij moved, for every critic: made when
/// the first entry of sample i needs them.
struct NearSteps {
  std::vector<std::vector<float>> up, down;
  std::vector<double> hu, hd;
};

void GradientCheck::sample(uint32_t i, uint32_t j, const std::vector<float> &qu,
                           const std::vector<float> &qd,
                           const std::vector<float> &up,
                           const std::vector<float> &down) {
  const std::size_t ai = std::size_t(i) * d + j;
  NearSteps near;
  for (uint32_t k = 0; k < K; ++k) {
    const std::size_t at = std::size_t(k) * n + i;
    const double got = g[at * d + j];
    const Quotients f =
        quotients(kSteps[0], qu[at], mid[at], qd[at], double(up[ai]) - a[ai],
                  double(a[ai]) - down[ai]);
    if (!f.agree) {
      ++skipped;
      continue;
    }
    ++compared;
    if (matches(got, f)) continue;
    const uint32_t entries = K * n * d;
    if (++rechecked * 10 > entries)
      throw std::runtime_error(
          "more than a tenth of the entries (" + std::to_string(rechecked) +
          " of " + std::to_string(entries) +
          ") differ from the central difference of q_values at step " +
          str(kSteps[0]) + ", too many to recheck at smaller steps; " +
          "the last: " + entry(k, i, j, got) + str(float(f.central)));
    std::vector<Quotients> tried = {f};
    for (std::size_t s = 1; s < kStepCount && !matches(got, tried.back());
         ++s) {
      if (near.up.size() < s) {
        std::vector<float> u = a, dn = a;
        u[ai] += kSteps[s];
        dn[ai] -= kSteps[s];
        near.up.push_back(q(u));
        near.down.push_back(q(dn));
        near.hu.push_back(double(u[ai]) - a[ai]);
        near.hd.push_back(double(a[ai]) - dn[ai]);
      }
      tried.push_back(quotients(kSteps[s], near.up[s - 1][at], mid[at],
                                near.down[s - 1][at], near.hu[s - 1],
                                near.hd[s - 1]));
    }
    if (matches(got, tried.back())) continue;
    throw std::runtime_error(entry(k, i, j, got) + at_steps(tried));
  }
}

/// The entries of action coordinate j of every sample and critic.
void GradientCheck::coordinate(uint32_t j) {
  std::vector<float> up = a, down = a;
  for (uint32_t i = 0; i < n; ++i) {
    up[std::size_t(i) * d + j] += kSteps[0];
    down[std::size_t(i) * d + j] -= kSteps[0];
  }
  const std::vector<float> qu = q(up), qd = q(down);
  for (uint32_t i = 0; i < n; ++i) sample(i, j, qu, qd, up, down);
}

/// The actor weights of each sample sum to 1, and the actions of the
/// gradients lie in the action box.
void expect_weights_and_box(const std::vector<std::vector<float>> &copies,
                            uint32_t n, uint32_t d, uint32_t K) {
  for (uint32_t i = 0; i < n && copies.size() == 3; ++i) {
    double sum = 0;
    for (uint32_t k = 0; k < K; ++k) sum += copies[2][std::size_t(i) * K + k];
    EXPECT(std::fabs(sum - 1.0) <= 1e-4, "the actor weights of sample " +
                                             std::to_string(i) + " sum to " +
                                             std::to_string(sum));
  }
  const std::vector<float> &a = copies[1];
  for (uint32_t i = 0; i < n * d; ++i) {
    const float lo = AlgorithmCase::kLow[i % d],
                hi = AlgorithmCase::kHigh[i % d];
    const float slack =
        kActionSlack * std::max({1.0f, std::fabs(lo), std::fabs(hi)});
    EXPECT(a[i] >= lo - slack && a[i] <= hi + slack,
           "actor action " + str(a[i]) + " is outside the action box");
  }
}

void gradients_match_differences(AlgorithmCase &c, AlgorithmHandle &alg) {
  c.suite.run(
      c.who + "action gradients match differences of the critic values", [&] {
        const vmfer_algorithm_t *x = alg.raw();
        const auto *cv = critic_values(x);
        if (!makes(alg, VMFER_FEEDBACK_ACTION_GRADIENTS))
          throw Skip("makes no action gradients");
        if (!cv) throw Skip("no critic-values extension");
        if (!makes(alg, VMFER_FEEDBACK_ACTOR_ACTIONS))
          throw Skip("does not report the actions of its gradients");
        std::vector<const char *> kinds = {VMFER_FEEDBACK_ACTION_GRADIENTS,
                                           VMFER_FEEDBACK_ACTOR_ACTIONS};
        if (makes(alg, VMFER_FEEDBACK_ACTOR_WEIGHTS))
          kinds.push_back(VMFER_FEEDBACK_ACTOR_WEIGHTS);
        std::vector<vmfer_feedback_block_t> blocks(kinds.size());
        c.suite.call("feedback compute");
        alg.feedback(c.batch, uint32_t(kinds.size()), kinds.data(),
                     blocks.data(), false);
        const uint32_t n = c.batch.size, d = c.batch.action_dim,
                       K = alg.info().num_critics;
        const auto copies = copy_blocks(alg, kinds, blocks, n);
        expect_weights_and_box(copies, n, d, K);
        // Central differences of Q_k in each action coordinate, at step h
        // for the whole batch. A ReLU kink within [a - h, a + h] makes the
        // quotient meaningless: such entries show as forward and backward
        // quotients that disagree, and are skipped (at most a tenth of them).
        // Two kinks, one on each side, can make the quotients agree on a
        // value that is not the gradient: an entry that differs from its
        // gradient is compared again at the smaller steps, with only its own
        // coordinate moved (Q of sample i depends only on its action), and
        // fails if it differs at every step. At most a tenth of the entries
        // are rechecked, which bounds the q_values calls.
        GradientCheck gc{c.suite, x, cv,        c.batch,   K,
                         n,       d, copies[0], copies[1], {}};
        gc.mid = gc.q(gc.a);
        for (uint32_t j = 0; j < d; ++j) gc.coordinate(j);
        const uint32_t skipped = gc.skipped, compared = gc.compared;
        EXPECT(
            skipped * 10 <= skipped + compared,
            std::to_string(skipped) + " of " +
                std::to_string(skipped + compared) +
                " entries have one-sided differences that disagree: the critic "
                "values are not smooth around the actions");
      });
}

}  // namespace

void check_algorithm_gradients(AlgorithmCase &c, AlgorithmHandle &alg) {
  critic_values_read_only(c, alg);
  gradients_match_differences(c, alg);
}

}  // namespace vmfer::host::check
