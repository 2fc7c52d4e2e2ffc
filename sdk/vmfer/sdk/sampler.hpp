// vmfer/sdk/sampler.hpp -- the C++ base class of a replay sampler plugin:
// Sampler and what its constructor gets (SamplerContext).
//
// Read by authors of samplers. A class derives from Sampler, has a static
// descriptor() and a constructor from a SamplerContext, and overrides
// insert() and sample(); the rest has defaults (no feedback consumed, one
// batch per actor update, update() ignores its feedback, save()/load()
// throw Unsupported, extension() returns nullptr). A sampler that draws by
// priorities learnt from feedback derives from replay::Prioritised
// (<vmfer/sdk/replay/prioritised.hpp>) instead and writes its rule alone.
//
// Importance weights: sample() writes one per slot, in (0, 1]. The host
// hands them to the algorithm with the batch (vmfer_batch_t::weight), and
// the algorithm multiplies each sample's loss by its weight; the shipped
// algorithms weight their critic loss and train the actor on the plain
// mean. A sampler that does not correct a bias returns weights of 1. The C
// tables are made from the class by glue/sampler_glue.hpp; the library is
// exported with VMFER_PLUGIN_LIBRARY (<vmfer/sdk/plugin.hpp>).
//
// Extensions. The SDK offers vmfer.sampler.refresh/1 itself when
// batches_per_draw() is above 1. Before that, it asks extension(id):
// whatever the object returns for an id, non-null, is the answer. So a
// sampler offers an extension of its own without any change to the SDK:
// return a static table of C functions for its id, whose functions turn the
// C instance back into the object with vmfer::sdk::object_of()
// (glue/sampler_glue.hpp):
//
//   struct org_example_priorities_t {
//     double (*total)(const vmfer_sampler_t *sampler);
//   };
//   class MyPer : public vmfer::sdk::Sampler {
//     static double total(const vmfer_sampler_t *sampler) {
//       return static_cast<MyPer &>(vmfer::sdk::object_of(sampler)).sum_;
//     }
//     const void *extension(const char *id) const override {
//       static const org_example_priorities_t table = {&total};
//       return std::strcmp(id, "org.example.priorities/1") == 0 ? &table
//                                                               : nullptr;
//     }
//     ...
//   };
//
// and name the id in the descriptor's offers. Such functions are C entry
// points: catch every exception inside them (the SDK's barrier covers only
// its own tables). An exception from extension() itself reads as nullptr.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <vmfer/ext/sampler-refresh.h>
#include <vmfer/feedback.h>
#include <vmfer/sampler.h>

#include "error.hpp"
#include "host.hpp"
#include "params.hpp"
#include "state.hpp"

namespace vmfer::sdk {

struct SamplerContext {
  const vmfer_sampler_setup_t &setup;
  Params params;
  Host host;
};

class Sampler {
 public:
  virtual ~Sampler() = default;
  /// The feedback kinds the sampler consumes (vmfer/feedback.h), each among
  /// the setup's sources. Called once after construction; the result is
  /// cached. None by default.
  virtual std::vector<std::string> feedback() const { return {}; }
  /// Batches the host draws from this sampler per actor update, >= 1,
  /// including the one trained on (the parameter batches_per_actor_update
  /// of the vMF samplers); the SDK offers the refresh extension
  /// (vmfer/ext/sampler-refresh.h, whose function keeps the ABI's name
  /// batches_per_draw) when it is above 1. Called once after construction.
  virtual uint32_t batches_per_actor_update() const {
    // A sampler written against 1.0 overrides batches_per_draw() instead.
#if defined(__GNUC__) || defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wdeprecated-declarations"
#endif
    return batches_per_draw();
#if defined(__GNUC__) || defined(__clang__)
#pragma GCC diagnostic pop
#endif
  }
  /// The 1.0 name of batches_per_actor_update(), still asked when a
  /// sampler overrides it; to be removed in 2.0.
  [[deprecated("override batches_per_actor_update() instead")]] virtual uint32_t
  batches_per_draw() const {
    return 1;
  }
  virtual void insert(uint32_t n, const uint64_t *slot,
                      const uint64_t *generation) = 0;
  virtual void sample(uint32_t n, double progress, uint64_t *slot_out,
                      float *weight_out) = 0;
  virtual void update(const vmfer_feedback_t & /*feedback*/) {}
  virtual void save(StateWriter &) const {
    throw Unsupported("this sampler cannot save its state");
  }
  virtual void load(StateReader &) {
    throw Unsupported("this sampler cannot load a state");
  }
  /// Any extension by id, looked up before the SDK's own (see the top of
  /// this file); nullptr when unsupported. object_of() turns the C instance
  /// back into this object.
  virtual const void *extension(const char * /*id*/) const { return nullptr; }
};

}  // namespace vmfer::sdk
