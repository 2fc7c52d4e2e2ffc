// per, per-rank: prioritised experience replay (Schaul, Quan, Antonoglou and
// Silver, "Prioritized Experience Replay", ICLR 2016), driven by the critic's
// absolute TD errors |delta_i| (VMFER_FEEDBACK_TD_ERROR). The draws, the
// importance weights, the generations and the state are the SDK's
// prioritised base (vmfer/sdk/replay/prioritised.hpp); here are the rules.
//
// Proportional variant ("per"), over the sum index:
//   p_i  = (|delta_i| + eps)^alpha                          (Sec. 3.3)
//   P(i) = p_i / sum_j p_j                                  (Eq. 1)
//   w_i  = (N P(i))^-beta / max_j (N P(j))^-beta = (p_min / p_i)^beta
// Rank variant ("per-rank"), over the rank index, keyed by |delta_i|:
//   P(i) = rank(i)^-alpha / sum_{r=1..N} r^-alpha,  rank 1 = largest |delta|
//   w_i  = (rank(i) / N)^(alpha beta)                  (max w at rank N)
// beta(progress) = beta0 + (1 - beta0) progress, annealed to 1 at the end of
// the run (beta_anneal = false keeps beta0 fixed, as the vMFER reference
// code does with beta = 0.6).
//
// New transitions get the largest priority seen so far, and at least 1 (as
// in the OpenAI baselines implementation), so each is likely to be replayed
// soon (Alg. 1, line 6). per's initial_priority > 0 fixes that priority
// instead: the vMFER reference code's 1e-8 leaves a new transition rarely
// drawn once older ones carry TD errors. A slot the ring buffer overwrites
// starts again from that value.
#include <vmfer/sdk/replay/prioritised.hpp>
#include <vmfer/sdk/vmfer.hpp>

#include <cmath>
#include <string>
#include <vector>

namespace {

using namespace vmfer::sdk;
using replay::Prioritised;
using replay::RankIndex;
using replay::SumIndex;

/// The parameters both variants read, with their defaults.
std::vector<Param> td_params(double alpha, double beta0) {
  return {real("alpha", alpha, "priority exponent alpha (0 = uniform)")
              .range(0.0, 10.0),
          real("beta0", beta0,
               "importance-sampling exponent beta at the start of the run")
              .range(0.0, 1.0),
          boolean("beta_anneal", true,
                  "anneal beta linearly from beta0 to 1 over the run; "
                  "false keeps beta0")};
}

/// The base's settings of a TD-error rule; zero: a priority may be 0.
replay::Settings td_settings(const char *id, const SamplerContext &ctx,
                             bool zero) {
  replay::Settings s;
  s.id = id;
  s.layout = replay::Layout::priorities_first;
  s.beta0 = ctx.params.real("beta0");
  s.beta_anneal = ctx.params.boolean("beta_anneal");
  s.rank_alpha = ctx.params.real("alpha");
  s.zero_priority = zero;
  return s;
}

/// Refuses a stream without TD errors.
void require_td(const char *id, const SamplerContext &ctx) {
  replay::require_source(id, ctx.setup, VMFER_FEEDBACK_TD_ERROR,
                         "the host makes TD errors on the critic stream "
                         "only; select it as critic_sampler.plugin");
}

/// |delta_i| of each sample: the feedback's TD errors, checked finite and
/// >= 0.
const float *td_errors(const std::string &id, const vmfer_feedback_t &fb) {
  const vmfer_feedback_td_error_t *td = replay::td_error_block(id, fb);
  if (!td) throw InvalidArgument(id + ": update: feedback without TD errors");
  return td->abs_error;
}

// ---------------------------------------------------------------------------

class Per final : public Prioritised<SumIndex> {
 public:
  static Descriptor descriptor() {
    std::vector<Param> params = td_params(0.6, 0.4);
    params.push_back(
        real("eps", 1e-6,
             "added to |td_error| so no transition has zero priority")
            .range(1e-12, 1.0));
    params.push_back(
        real("initial_priority", 0.0,
             "priority p of a new transition; 0 = the largest priority seen "
             "so far, and at least 1 (Schaul et al.); the vMFER reference "
             "code's 1e-8 leaves new transitions rarely drawn")
            .at_least(0.0));
    return {"per",
            "Prioritised replay (proportional)",
            "1.0.0",
            "Proportional prioritised experience replay (Schaul et al. 2016): "
            "P(i) proportional to (|td_error| + eps)^alpha through a sum-tree, "
            "importance weights (N P(i))^-beta normalised by the buffer's "
            "largest weight, beta annealed from beta0 to 1 over the run, new "
            "transitions at the largest priority seen (or initial_priority).",
            std::move(params),
            {},
            {VMFER_FEEDBACK_TD_ERROR}};
  }

  explicit Per(const SamplerContext &ctx)
      : Prioritised(ctx, td_settings("per", ctx, false)),
        alpha_(ctx.params.real("alpha")),
        eps_(ctx.params.real("eps")),
        initial_(ctx.params.real("initial_priority")) {
    require_td("per", ctx);
  }

  std::vector<std::string> feedback() const override {
    return {VMFER_FEEDBACK_TD_ERROR};
  }

 protected:
  double initial_priority() const override {
    return initial_ > 0.0 ? initial_ : std::max(1.0, largest_seen());
  }
  void priorities(const vmfer_feedback_t &fb, double *p) override {
    const float *td = td_errors("per", fb);
    for (uint32_t i = 0; i < fb.size; ++i) {
      p[i] = std::pow(std::fabs(td[i]) + eps_, alpha_);
      if (!std::isfinite(p[i]))  // a huge |delta| with a large alpha
        throw NotFinite("per: update: priority (|td_error[" +
                        std::to_string(i) + "]| + eps)^alpha overflows");
    }
  }
  void report(const vmfer_feedback_t &) override {
    const double n = static_cast<double>(book().count());
    if (n == 0) return;
    host().metric("beta", beta());
    host().metric("priority_mean", index().total() / n);
    host().metric("priority_max", std::max(1.0, largest_seen()));
    host().metric("ess_frac", index().ess_fraction(book().count()));
  }

 private:
  double alpha_, eps_, initial_;
};

// ---------------------------------------------------------------------------

class PerRank final : public Prioritised<RankIndex> {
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
            td_params(0.7, 0.5),
            {},
            {VMFER_FEEDBACK_TD_ERROR}};
  }

  explicit PerRank(const SamplerContext &ctx)
      : Prioritised(ctx, td_settings("per-rank", ctx, true)) {
    require_td("per-rank", ctx);  // the keys are |delta| itself, maybe 0
  }

  std::vector<std::string> feedback() const override {
    return {VMFER_FEEDBACK_TD_ERROR};
  }

 protected:
  double initial_priority() const override {
    return std::max(1.0, largest_seen());
  }
  void priorities(const vmfer_feedback_t &fb, double *key) override {
    const float *td = td_errors("per-rank", fb);
    for (uint32_t i = 0; i < fb.size; ++i) key[i] = std::fabs(td[i]);
  }
  void report(const vmfer_feedback_t &) override {
    if (book().count() == 0) return;
    host().metric("beta", beta());
    host().metric("ess_frac", index().ess_fraction(book().count()));
  }
};

}  // namespace

VMFER_PLUGIN_LIBRARY(Per, PerRank)
