// td-mix: prioritised replay whose priority mixes a sample's own absolute
// TD error with the mean of its batch, the priority mixture of R2D2
// (Kapturowski et al., "Recurrent Experience Replay in Distributed
// Reinforcement Learning", ICLR 2019, Sec. 2.3, there over the steps of a
// sequence):
//
//   p_i  = (eta |delta_i| + (1 - eta) mean_batch |delta| + eps)^alpha
//   P(i) = p_i / sum_j p_j,   w_i = (N P(i))^-beta / max_j (N P(j))^-beta
//
// with beta annealed from 0.4 to 1 over the run and new transitions at the
// largest priority seen (1 before any). eta = 1 is proportional PER; a
// smaller eta keeps one large error from taking over the draws.
//
// The SDK's prioritised base (vmfer/sdk/replay/prioritised.hpp) does the
// draws, the importance weights, the generations, the checks and the
// state; this file holds the rule alone: priorities(),
// initial_priority() and the metrics of report().
#include <vmfer/sdk/replay/prioritised.hpp>
#include <vmfer/sdk/vmfer.hpp>

#include <cmath>
#include <string>
#include <vector>

namespace {

using namespace vmfer::sdk;

class TdMix final : public replay::Prioritised<replay::SumIndex> {
 public:
  static Descriptor descriptor() {
    return {"td-mix",
            "TD error mixed with the batch mean",
            "1.0.0",
            "P(i) proportional to (eta |td_error_i| + (1 - eta) mean of the "
            "batch + eps)^alpha (R2D2's mixture); importance weights with "
            "beta annealed from 0.4 to 1.",
            {real("eta", 0.9, "weight of a sample's own |td_error|")
                 .range(0.0, 1.0),
             real("alpha", 0.6, "priority exponent (0 = uniform)")
                 .range(0.0, 10.0)},
            {},
            {VMFER_FEEDBACK_TD_ERROR}};
  }

  explicit TdMix(const SamplerContext &ctx)
      : Prioritised(ctx, {"td-mix", 0.4, true}),
        eta_(ctx.params.real("eta")),
        alpha_(ctx.params.real("alpha")) {
    replay::require_source("td-mix", ctx.setup, VMFER_FEEDBACK_TD_ERROR,
                           "select it as critic_sampler.plugin");
  }

  std::vector<std::string> feedback() const override {
    return {VMFER_FEEDBACK_TD_ERROR};
  }

 protected:
  // The hook: one priority per sample of the feedback (checked finite
  // and > 0 by the base, which also drops stale samples).
  void priorities(const vmfer_feedback_t &fb, double *p) override {
    const auto *td = replay::td_error_block("td-mix", fb);  // finite, >= 0
    if (!td) throw InvalidArgument("td-mix: update: no TD errors");
    double mean = 0.0;  // over the current samples: stale ones change nothing
    uint32_t m = 0;
    for (uint32_t i = 0; i < fb.size; ++i)
      if (current(fb, i)) {
        mean += td->abs_error[i];
        ++m;
      }
    if (m > 0) mean /= m;
    for (uint32_t i = 0; i < fb.size; ++i)
      p[i] =
          std::pow(eta_ * td->abs_error[i] + (1 - eta_) * mean + 1e-6, alpha_);
  }
  double initial_priority() const override { return largest_seen(); }
  // Metrics for train.csv (critic_sampler/ess_frac and beta).
  void report(const vmfer_feedback_t &) override {
    if (book().count() == 0) return;
    host().metric("ess_frac", index().ess_fraction(book().count()));
    host().metric("beta", beta());
  }

 private:
  double eta_, alpha_;
};

}  // namespace

VMFER_PLUGIN_LIBRARY(TdMix)
