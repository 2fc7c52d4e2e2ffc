// vmfer/sdk/algorithm.hpp -- the C++ base class of an algorithm plugin:
// Algorithm and what its constructor gets (AlgorithmContext).
//
// Read by authors of algorithms. A class derives from Algorithm, has a
// static descriptor() and a constructor from an AlgorithmContext, and
// overrides info(), act(), update_critic(), actor_update_due() and
// update_actor(); the rest has defaults (no feedback, no critic values,
// save()/load() throw Unsupported, extension() returns nullptr). The C
// tables are made from the class by glue/algorithm_glue.hpp; the library is
// exported with VMFER_PLUGIN_LIBRARY (<vmfer/sdk/plugin.hpp>). An ensemble
// actor-critic on the SDK's networks can start from nn::ActorCritic
// (<vmfer/sdk/nn/actor_critic.hpp>), which implements the feedback, the
// critic values and the state blob for it.
//
// Extensions. The SDK offers two extensions from the virtual members below:
// vmfer.algorithm.feedback/1 (has_action_gradients()) and
// vmfer.algorithm.critic-values/1 (has_critic_values()). Before either, it
// asks extension(id): whatever the object returns for an id, non-null, is
// the answer. So an algorithm offers an extension of its own, or its own
// vmfer.algorithm.feedback/1 table (for feedback kinds of its own, which
// then replaces the SDK's), without any change to the SDK: return a static
// table of C functions for its id, whose functions turn the C instance back
// into the object with vmfer::sdk::object_of() (glue/algorithm_glue.hpp):
//
//   struct org_example_temperature_t {
//     double (*alpha)(const vmfer_algorithm_t *algorithm);
//   };
//   class MySac : public vmfer::sdk::Algorithm {
//     static double alpha(const vmfer_algorithm_t *algorithm) {
//       return static_cast<MySac &>(vmfer::sdk::object_of(algorithm)).alpha_;
//     }
//     const void *extension(const char *id) const override {
//       static const org_example_temperature_t table = {&alpha};
//       return std::strcmp(id, "org.example.temperature/1") == 0 ? &table
//                                                                : nullptr;
//     }
//     ...
//   };
//
// and name the id in the descriptor's offers. Such functions are C entry
// points: catch every exception inside them (the SDK's barrier covers only
// its own tables). An exception from extension() itself reads as nullptr.
//
// Layouts. The SDK (this file and vmfer/sdk/nn/) writes the layout of an
// array of floats as the ABI does: its sizes from the outermost index to the
// innermost, the last one contiguous. n x A is n samples of A floats each,
// sample i's j-th at i * A + j (sample-major: an action batch, the a_i of
// the actor); K x n is critic k's n values at k * n + i (critic-major); K x
// n x A is K blocks of n x A, g_k(s_i) at (k * n + i) * A (the action
// gradients); n x K is sample i's K weights at i * K + k. A buffer sized for
// the largest batch is written with max_batch for n (K x max_batch x A).
// The networks' matrix products (vmfer/sdk/nn/blas.hpp, mlp.hpp,
// kernels.hpp) read the same memory as column-major matrices, one column a
// sample: their formulas give the matrices' shapes, rows x columns, marked
// column-major, so that the n x d batch is the column-major d x n matrix.
#pragma once

#include <cstdint>

#include <vmfer/algorithm.h>
#include <vmfer/batch.h>
#include <vmfer/ext/algorithm-critic-values.h>
#include <vmfer/ext/algorithm-feedback.h>
#include <vmfer/feedback/action-gradients.h>
#include <vmfer/feedback/actor-actions.h>
#include <vmfer/feedback/actor-weights.h>

#include "error.hpp"
#include "host.hpp"
#include "params.hpp"
#include "state.hpp"

namespace vmfer::sdk {

struct AlgorithmContext {
  const vmfer_algorithm_setup_t &setup;
  Params params;
  Host host;
};

class Algorithm {
 public:
  virtual ~Algorithm() = default;
  /// Called once after construction; the result is cached.
  virtual vmfer_algorithm_info_t info() const = 0;
  virtual void act(uint32_t n, const float *obs, bool deterministic,
                   float *action_out) = 0;
  virtual void update_critic(const vmfer_batch_t &batch,
                             float *td_error_out) = 0;
  virtual bool actor_update_due() = 0;
  virtual void update_actor(const vmfer_batch_t &batch) = 0;
  /// Ensemble feedback for samplers (vmfer/ext/algorithm-feedback.h with
  /// the kinds vmfer.feedback.action-gradients/1 and
  /// vmfer.feedback.actor-weights/1): return true and override both members
  /// below. Each writes the K x n x A action gradients g_k(s_i) =
  /// dQ_k(s_i, a)/da at the actor's actions (critic-major, as
  /// vmfer_feedback_action_gradients.gradients) to gradients_out and the
  /// n x K weights of the critics in the actor loss (sample-major, rows >= 0
  /// summing to 1) to weights_out. Both buffers belong to the SDK, sized
  /// for max_batch_size.
  virtual bool has_action_gradients() const { return false; }
  /// The feedback of batch without any update.
  virtual void action_gradients(const vmfer_batch_t &, float * /*gradients*/,
                                float * /*weights*/) {
    throw Unsupported("this algorithm has no action gradients");
  }
  /// update_actor(batch), writing the feedback from the same passes, as
  /// action_gradients() would have before the step.
  virtual void update_actor_with_gradients(const vmfer_batch_t &,
                                           float * /*gradients*/,
                                           float * /*weights*/) {
    throw Unsupported("this algorithm has no action gradients");
  }
  /// The actions a_i at which the last action_gradients() or
  /// update_actor_with_gradients() took the gradients: n x A floats,
  /// sample-major, in a buffer of the algorithm's (sized for
  /// max_batch_size) that stays valid until its next call. With gradients,
  /// an override that returns non-null from construction on makes the SDK
  /// offer vmfer.feedback.actor-actions/1 too; nullptr (the default) offers
  /// no such kind.
  virtual const float *actor_actions() const { return nullptr; }
  /// The critic-values extension (vmfer/ext/algorithm-critic-values.h): return
  /// true and override critic_values(), which writes Q_k(s_i, a_i) for the n
  /// pairs (obs n x obs_dim, act n x action_dim, sample-major) to q_out,
  /// K x n floats critic-major, and must change nothing that a later call
  /// sees (no random draws, no updates). The SDK checks the pointers, n
  /// (1 .. max_batch_size) and that the inputs are finite first.
  virtual bool has_critic_values() const { return false; }
  virtual void critic_values(uint32_t /*n*/, const float * /*obs*/,
                             const float * /*act*/, float * /*q_out*/) {
    throw Unsupported("this algorithm does not report critic values");
  }
  virtual void save(StateWriter &) const {
    throw Unsupported("this algorithm cannot save its state");
  }
  virtual void load(StateReader &) {
    throw Unsupported("this algorithm cannot load a state");
  }
  /// Any extension by id, looked up before the SDK's own (see the top of
  /// this file: so a plugin may also offer its own
  /// vmfer.algorithm.feedback/1 table, for kinds of its own); nullptr when
  /// unsupported. A table's functions get the C instance; object_of() gives
  /// back this object.
  virtual const void *extension(const char * /*id*/) const { return nullptr; }
};

}  // namespace vmfer::sdk
