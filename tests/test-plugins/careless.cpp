// careless: a valid prioritised sampler (P(i) proportional to the TD error
// plus eps, importance weights (p_min / p_i)^beta), and one library per
// mistake a new sampler author makes that `vmfer check` must fail. One flaw,
// chosen by a CARELESS_* definition:
//   CARELESS_RESERVED    its info() has a reserved field that is not zero
//   CARELESS_NEEDS_ONLY  lists TD errors in the descriptor's needs only:
//                        info() consumes nothing, so it would never receive
//                        feedback
//   CARELESS_UNLISTED    consumes TD errors and cannot be created without
//                        them, but the descriptor's needs do not list them
//   CARELESS_STALE       applies feedback about stale generations
//   CARELESS_HEAVY       importance weights (N P(i))^-1, not normalised:
//                        above 1 once feedback has made priorities unequal
// Without a flaw the library passes every check. SAMPLER_ID names the
// plugin.
#include <vmfer/sdk/replay/slots.hpp>
#include <vmfer/sdk/vmfer.hpp>

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#ifndef SAMPLER_ID
#define SAMPLER_ID "careless"
#endif

namespace {

using namespace vmfer::sdk;

constexpr double kEps = 1e-3, kBeta = 0.5;

class Careless final : public Sampler {
 public:
  static Descriptor descriptor() {
#ifdef CARELESS_UNLISTED
    std::vector<std::string> needs;  // the bug: TD errors are not listed
#else
    std::vector<std::string> needs = {VMFER_FEEDBACK_TD_ERROR};
#endif
    return {SAMPLER_ID,
            "Careless test sampler",
            "1.0.0",
            "Proportional priorities from TD errors with a linear scan; a "
            "test double of vmfer check.",
            {},
            {},
            needs};
  }
  explicit Careless(const SamplerContext &ctx)
      : capacity_(ctx.setup.capacity),
        max_batch_(ctx.setup.max_batch_size),
        book_(ctx.setup.capacity),
        priority_(ctx.setup.capacity, 1.0),
        rng_(ctx.setup.seed) {
    replay::require_source(SAMPLER_ID, ctx.setup, VMFER_FEEDBACK_TD_ERROR,
                           "use it as the critic sampler");
  }
  std::vector<std::string> feedback() const override {
#ifdef CARELESS_NEEDS_ONLY
    return {};  // the bug: the descriptor's needs say TD errors
#else
    return {VMFER_FEEDBACK_TD_ERROR};
#endif
  }
  void insert(uint32_t n, const uint64_t *slot, const uint64_t *gen) override {
    replay::check_insert(SAMPLER_ID, n, slot, capacity_);
    for (uint32_t i = 0; i < n; ++i) {
      book_.insert(slot[i], gen[i]);
      priority_[slot[i]] = 1.0;
      if (slot[i] + 1 > size_) size_ = slot[i] + 1;
    }
  }
  void sample(uint32_t n, double, uint64_t *slot, float *weight) override {
    if (book_.count() == 0)
      throw InvalidState(SAMPLER_ID ": sample: nothing inserted");
    double sum = 0, low = 0;
    for (uint64_t s = 0; s < size_; ++s) {
      if (!book_.stored(s)) continue;
      sum += priority_[s];
      low = low == 0 ? priority_[s] : std::min(low, priority_[s]);
    }
    for (uint32_t i = 0; i < n; ++i) {
      const uint64_t s = draw(sum);
      slot[i] = s;
#ifdef CARELESS_HEAVY
      // The bug: (N P(i))^-1 without the normalisation by the largest.
      weight[i] = float(sum / (double(book_.count()) * priority_[s]));
#else
      weight[i] = float(std::pow(low / priority_[s], kBeta));
#endif
    }
  }
  void update(const vmfer_feedback_t &fb) override {
    replay::check_feedback(SAMPLER_ID, fb, capacity_, max_batch_);
    const auto *td = replay::td_error_block(SAMPLER_ID, fb);
    if (!td) throw InvalidArgument(SAMPLER_ID ": update: no TD errors");
    for (uint32_t i = 0; i < fb.size; ++i) {
#ifndef CARELESS_STALE  // the bug: every entry is applied
      if (!book_.current(fb.slot[i], fb.generation[i])) continue;
#endif
      priority_[fb.slot[i]] = double(td->abs_error[i]) + kEps;
    }
  }

 private:
  /// A stored slot with probability priority / sum.
  uint64_t draw(double sum) {
    double u = rng_.uniform() * sum;
    uint64_t last = 0;
    for (uint64_t s = 0; s < size_; ++s) {
      if (!book_.stored(s)) continue;
      last = s;
      if (u < priority_[s]) return s;
      u -= priority_[s];
    }
    return last;
  }

  uint64_t capacity_;
  uint32_t max_batch_;
  replay::SlotBook book_;
  std::vector<double> priority_;
  uint64_t size_ = 0;
  Rng rng_;
};

}  // namespace

#ifndef CARELESS_RESERVED
VMFER_PLUGIN_LIBRARY(Careless)
#else
// The library's own entry around the SDK's: every instance it creates has
// reserved = 1 in its info().
namespace {

using Sdk = vmfer::sdk::detail::Library<Careless>;

int32_t create(const vmfer_sampler_factory_t *, const char *id,
               const vmfer_sampler_setup_t *setup, const vmfer_params_t *params,
               const vmfer_host_t *host, const vmfer_sampler_t **out,
               char *error, uint32_t size) {
  const auto &sdk = vmfer::sdk::detail::sampler_factory;
  const int32_t st =
      sdk.create(&sdk, id, setup, params, host, out, error, size);
  if (st == VMFER_OK)  // the bug
    const_cast<vmfer_sampler_info_t *>((*out)->info(*out))->reserved = 1;
  return st;
}

const vmfer_sampler_factory_t factory = {
    vmfer::sdk::detail::sampler_factory.count,
    vmfer::sdk::detail::sampler_factory.descriptor, &create};

const void *get_factory(const char *id) {
  const void *f = Sdk::get_factory(id);
  return f == &vmfer::sdk::detail::sampler_factory ? &factory : f;
}

}  // namespace

extern "C" VMFER_EXPORT const vmfer_entry_t vmfer_entry = {
    VMFER_ABI_VERSION_INIT, &Sdk::init, &Sdk::deinit, &get_factory};
#endif
