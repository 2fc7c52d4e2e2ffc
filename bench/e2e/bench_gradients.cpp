// bench-gradients: uniform draws that ask the algorithm for the per-critic
// action gradients (the feedback the vMF samplers need) and do nothing with
// them. Through e2e_updates.sh its rate against "same" is the ceiling of any
// sampler with that feedback: the learner's extra critic pass and the
// separate actor batch, with a sampler that costs what uniform costs. It
// cannot save its state (the runs of e2e_updates.sh are not checkpointed).
#include <vmfer/sdk/vmfer.hpp>

#include <string>
#include <vector>

namespace {

using namespace vmfer::sdk;

class BenchGradients final : public Sampler {
 public:
  static Descriptor descriptor() {
    return {"bench-gradients",
            "Uniform with gradient feedback (benchmark)",
            "1.0.0",
            "Draws uniformly with replacement and asks for the per-critic "
            "action gradients, which it ignores: the cost of the feedback "
            "alone, for end-to-end speed measurements.",
            {},
            {},
            {VMFER_FEEDBACK_ACTION_GRADIENTS}};
  }

  explicit BenchGradients(const SamplerContext &ctx)
      : stored_(ctx.setup.capacity, 0), rng_(ctx.setup.seed) {}

  std::vector<std::string> feedback() const override {
    return {VMFER_FEEDBACK_ACTION_GRADIENTS};
  }

  void insert(uint32_t n, const uint64_t *slot, const uint64_t *) override {
    for (uint32_t i = 0; i < n; ++i) {
      require(slot[i] < stored_.size(), "insert: slot out of range");
      if (!stored_[slot[i]]) filled_.push_back(slot[i]);
      stored_[slot[i]] = 1;
    }
  }

  void sample(uint32_t n, double, uint64_t *slot, float *weight) override {
    if (filled_.empty()) throw InvalidState("sample: the buffer is empty");
    for (uint32_t i = 0; i < n; ++i) {
      slot[i] = filled_[rng_.below(filled_.size())];
      weight[i] = 1.0f;
    }
  }

  void update(const vmfer_feedback_t &) override {}

 private:
  std::vector<uint8_t> stored_;   // capacity: 1 where a slot holds data
  std::vector<uint64_t> filled_;  // the slots holding data, in insert order
  Rng rng_;
};

}  // namespace

VMFER_PLUGIN_LIBRARY(BenchGradients)
