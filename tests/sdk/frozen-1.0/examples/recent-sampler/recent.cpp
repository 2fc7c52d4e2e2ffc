// recent: Emphasizing Recent Experience (ERE; C. Wang and K. Ross,
// "Boosting Soft Actor-Critic: Emphasizing Recent Experience without
// Forgetting the Past", arXiv:1906.04009, 2019). Each draw takes its batch
// uniformly from the c_k most recently written transitions:
//
//   c_k = min(max(N * eta^(k * 1000 / K), c_min), N)
//   eta = eta0 + (eta_final - eta0) * progress
//
// N is the number of stored transitions, k = 1 .. K counts the draws of a
// cycle of K. In the paper the agent makes K updates after each episode,
// with k counting them; the host here makes its updates during the
// episodes, so the cycle runs over consecutive draws instead: over K draws
// the window shrinks from nearly N to N eta^1000, then starts again. Old
// data is never dropped (c_k >= c_min), recent data is drawn more often.
// progress is the fraction of the run done, which the host passes to
// sample(); with eta_final = 1 the draws become uniform towards the end.
// Importance weights are 1, as in the paper. No feedback is consumed.
#include <vmfer/sdk/replay/slots.hpp>
#include <vmfer/sdk/vmfer.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "recency.hpp"

namespace {

using namespace vmfer::sdk;

class Recent final : public Sampler {
 public:
  static Descriptor descriptor() {
    return {"recent",
            "Emphasizing recent experience (ERE)",
            "1.0.0",
            "Wang and Ross 2019: draws uniformly among the c_k most recent "
            "transitions, c_k = max(N eta^(1000 k / K), c_min), k = 1 .. K "
            "over a cycle of K draws; eta anneals from eta0 to eta_final "
            "over the run. Importance weights are 1.",
            {real("eta0", 0.996,
                  "eta at the start of the run: how strongly recent data is "
                  "emphasised (1 = uniform)")
                 .range(1e-6, 1.0),
             real("eta_final", 1.0,
                  "eta at the end of the run; eta moves linearly from eta0 "
                  "with the run's progress")
                 .range(1e-6, 1.0),
             integer("c_min", 5000,
                     "the smallest window, in transitions (all of them "
                     "while fewer are stored)")
                 .at_least(1),
             integer("cycle", 1000,
                     "K: draws per cycle of shrinking windows (the paper's "
                     "updates after an episode of 1000 steps)")
                 .at_least(1)}};
  }

  explicit Recent(const SamplerContext &ctx)
      : capacity_(ctx.setup.capacity),
        eta0_(ctx.params.real("eta0")),
        eta_final_(ctx.params.real("eta_final")),
        c_min_(static_cast<uint64_t>(ctx.params.integer("c_min"))),
        cycle_(static_cast<uint64_t>(ctx.params.integer("cycle"))),
        host_(ctx.host),
        recency_(ctx.setup.capacity),
        rng_(ctx.setup.seed) {}

  void insert(uint32_t n, const uint64_t *slot, const uint64_t *) override {
    replay::check_insert("recent", n, slot, capacity_);  // all or nothing
    for (uint32_t i = 0; i < n; ++i) recency_.write(slot[i]);
  }

  void sample(uint32_t n, double progress, uint64_t *slot,
              float *weight) override {
    const uint64_t stored = recency_.size();
    if (stored == 0) throw InvalidState("sample: the buffer is empty");
    const double eta =
        eta0_ + (eta_final_ - eta0_) * std::clamp(progress, 0.0, 1.0);
    const uint64_t k = draws_ % cycle_ + 1;
    const double c = static_cast<double>(stored) *
                     std::pow(eta, 1000.0 * static_cast<double>(k) /
                                       static_cast<double>(cycle_));
    const uint64_t window =
        std::min(std::max(static_cast<uint64_t>(c), c_min_), stored);
    for (uint32_t i = 0; i < n; ++i) {
      slot[i] = recency_.newest(rng_.below(window));
      weight[i] = 1.0f;
    }
    ++draws_;
    host_.metric("eta", eta);
    host_.metric("window_fraction",
                 static_cast<double>(window) / static_cast<double>(stored));
  }

  void save(StateWriter &w) const override {
    w.begin("recent", 1);
    w.vector(recency_.oldest_first());
    w.value(draws_);
    w.value(rng_.state());
  }

  void load(StateReader &r) override {
    r.expect("recent", 1);
    std::vector<uint64_t> slots;
    r.vector(slots);
    std::vector<uint8_t> seen(capacity_, 0);
    for (uint64_t s : slots) {
      if (s >= capacity_ || seen[s])
        throw IoError("recent: state lists a bad or repeated slot");
      seen[s] = 1;
    }
    const auto draws = r.value<uint64_t>();
    const auto rng = r.value<Rng::State>();
    // Everything is read and checked: only now change the instance.
    recency_.assign(slots);
    draws_ = draws;
    rng_.set_state(rng);
  }

 private:
  uint64_t capacity_;
  double eta0_, eta_final_;
  uint64_t c_min_, cycle_;
  Host host_;
  Recency recency_;     // the stored slots, by the time they were written
  uint64_t draws_ = 0;  // sample() calls so far: k = draws_ % K + 1
  Rng rng_;
};

}  // namespace

VMFER_PLUGIN_LIBRARY(Recent)
