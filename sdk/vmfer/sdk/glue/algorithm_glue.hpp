// vmfer/sdk/glue/algorithm_glue.hpp -- the C table of an algorithm instance
// (vmfer_algorithm_t, vmfer/algorithm.h) made from an Algorithm object
// (vmfer/sdk/algorithm.hpp): batch and argument checks, the exception
// barrier, the feedback extension vmfer.algorithm.feedback/1 with its
// buffers, the critic-values extension, and object_of() for a plugin's own
// extension tables.
//
// Read by whoever changes the SDK's C glue, and by authors of algorithms who
// want to know what the SDK checks before their code runs.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <vmfer/algorithm.h>
#include <vmfer/batch.h>
#include <vmfer/ext/algorithm-critic-values.h>
#include <vmfer/ext/algorithm-feedback.h>
#include <vmfer/feedback/action-gradients.h>
#include <vmfer/feedback/actor-actions.h>
#include <vmfer/feedback/actor-weights.h>

#include "../algorithm.hpp"
#include "../error.hpp"
#include "../state.hpp"
#include "barrier.hpp"

namespace vmfer::sdk {

namespace detail {

struct AlgorithmInstance {
  vmfer_algorithm_t c{};
  std::unique_ptr<Algorithm> obj;
  vmfer_algorithm_info_t info{};
  std::string error;
  // Ensemble feedback: the sources, their shapes, and the blocks' buffers.
  uint32_t max_batch = 0, action_dim = 0;
  bool ensemble = false;
  std::vector<float> grads, weights;  // K x max_batch x A; max_batch x K
  vmfer_feedback_action_gradients_shape_t grad_shape{};
  vmfer_feedback_actor_weights_shape_t weight_shape{};
  vmfer_feedback_source_t sources[3]{};
  vmfer_feedback_action_gradients_t grad_block{};
  vmfer_feedback_actor_weights_t weight_block{};
  // The actor actions (a third source when the algorithm reports them).
  uint32_t obs_dim = 0, source_count = 0;
  bool actions = false, critic_values = false;
  vmfer_feedback_actor_actions_shape_t action_shape{};
  vmfer_feedback_actor_actions_t action_block{};

  static AlgorithmInstance &of(const vmfer_algorithm_t *self) {
    return *static_cast<AlgorithmInstance *>(self->plugin_data);
  }
  static const vmfer_algorithm_info_t *info_fn(const vmfer_algorithm_t *self) {
    return &of(self).info;
  }
  static const char *last_error(const vmfer_algorithm_t *self) {
    return of(self).error.c_str();
  }
  /// Throws InvalidArgument unless batch is a batch of this setup (batch.h):
  /// not NULL, size 1 .. max_batch_size, the setup's dimensions, obs set.
  /// Builds no message unless it throws.
  void check_batch(const vmfer_batch_t *batch, const char *call) const {
    if (!batch) throw InvalidArgument(std::string(call) + ": batch is NULL");
    if (batch->size < 1)
      throw InvalidArgument(std::string(call) + ": batch size is 0");
    if (batch->size > max_batch)
      throw InvalidArgument(
          std::string(call) + ": batch of " + std::to_string(batch->size) +
          " exceeds the setup's max_batch_size " + std::to_string(max_batch));
    if (batch->obs_dim != obs_dim || batch->action_dim != action_dim)
      throw InvalidArgument(
          std::string(call) + ": batch dimensions obs " +
          std::to_string(batch->obs_dim) + ", action " +
          std::to_string(batch->action_dim) + " differ from the setup's " +
          std::to_string(obs_dim) + ", " + std::to_string(action_dim));
    if (!batch->obs) throw InvalidArgument(std::string(call) + ": obs is NULL");
  }
  static int32_t act(const vmfer_algorithm_t *self, uint32_t n,
                     const float *obs, int32_t deterministic, float *action) {
    auto &in = of(self);
    return barrier(in.error, [&] {
      require(obs && action, "act: NULL argument");
      in.obj->act(n, obs, deterministic != 0, action);
    });
  }
  static int32_t update_critic(const vmfer_algorithm_t *self,
                               const vmfer_batch_t *batch, float *td) {
    auto &in = of(self);
    return barrier(in.error, [&] {
      in.check_batch(batch, "update_critic");
      in.obj->update_critic(*batch, td);
    });
  }
  static int32_t actor_update_due(const vmfer_algorithm_t *self, int32_t *due) {
    auto &in = of(self);
    return barrier(in.error, [&] {
      require(due != nullptr, "actor_update_due: due_out is NULL");
      *due = 0;
      *due = in.obj->actor_update_due() ? 1 : 0;
    });
  }
  static int32_t update_actor(const vmfer_algorithm_t *self,
                              const vmfer_batch_t *batch) {
    auto &in = of(self);
    return barrier(in.error, [&] {
      in.check_batch(batch, "update_actor");
      in.obj->update_actor(*batch);
    });
  }
  // vmfer.algorithm.feedback/1 for the ensemble kinds.
  static uint32_t fb_count(const vmfer_algorithm_t *self) {
    return of(self).source_count;
  }
  static const vmfer_feedback_source_t *fb_source(const vmfer_algorithm_t *self,
                                                  uint32_t i) {
    auto &in = of(self);
    return i < in.source_count ? &in.sources[i] : nullptr;
  }
  int32_t feedback(const vmfer_batch_t *batch, uint32_t count,
                   const char *const *kinds, vmfer_feedback_block_t *blocks,
                   bool train) {
    return barrier(error, [&] {
      require(count == 0 || (kinds && blocks), "feedback: NULL argument");
      check_batch(batch, "feedback");
      bool want_actions = false;
      for (uint32_t j = 0; j < count; ++j) {
        require(kinds[j] != nullptr, "feedback: kind is NULL");
        const bool mine =
            std::strcmp(kinds[j], VMFER_FEEDBACK_ACTION_GRADIENTS) == 0 ||
            std::strcmp(kinds[j], VMFER_FEEDBACK_ACTOR_WEIGHTS) == 0 ||
            (actions &&
             std::strcmp(kinds[j], VMFER_FEEDBACK_ACTOR_ACTIONS) == 0);
        if (!mine)
          throw InvalidArgument(std::string("feedback: kind '") + kinds[j] +
                                "' is not one this algorithm makes");
        if (std::strcmp(kinds[j], VMFER_FEEDBACK_ACTOR_ACTIONS) == 0)
          want_actions = true;
      }
      if (train)
        obj->update_actor_with_gradients(*batch, grads.data(), weights.data());
      else
        obj->action_gradients(*batch, grads.data(), weights.data());
      grad_block = {info.num_critics, action_dim, grads.data()};
      weight_block = {info.num_critics, 0, weights.data()};
      if (want_actions) {
        const float *a = obj->actor_actions();
        if (!a)
          throw Error(VMFER_ERROR_INTERNAL,
                      "feedback: actor_actions() returned nullptr");
        action_block = {action_dim, 0, a};
      }
      for (uint32_t j = 0; j < count; ++j) {
        if (std::strcmp(kinds[j], VMFER_FEEDBACK_ACTION_GRADIENTS) == 0)
          blocks[j] = {VMFER_FEEDBACK_ACTION_GRADIENTS, &grad_block};
        else if (std::strcmp(kinds[j], VMFER_FEEDBACK_ACTOR_WEIGHTS) == 0)
          blocks[j] = {VMFER_FEEDBACK_ACTOR_WEIGHTS, &weight_block};
        else
          blocks[j] = {VMFER_FEEDBACK_ACTOR_ACTIONS, &action_block};
      }
    });
  }
  static int32_t fb_compute(const vmfer_algorithm_t *self,
                            const vmfer_batch_t *batch, uint32_t count,
                            const char *const *kinds,
                            vmfer_feedback_block_t *blocks) {
    return of(self).feedback(batch, count, kinds, blocks, false);
  }
  static int32_t fb_update(const vmfer_algorithm_t *self,
                           const vmfer_batch_t *batch, uint32_t count,
                           const char *const *kinds,
                           vmfer_feedback_block_t *blocks) {
    return of(self).feedback(batch, count, kinds, blocks, true);
  }
  // vmfer.algorithm.critic-values/1.
  static int32_t q_values(const vmfer_algorithm_t *self, uint32_t n,
                          const float *obs, const float *act, float *q_out) {
    auto &in = of(self);
    return barrier(in.error, [&] {
      require(obs && act && q_out, "q_values: NULL argument");
      if (n < 1 || n > in.max_batch)
        throw InvalidArgument("q_values: n = " + std::to_string(n) +
                              " is outside 1 .. max_batch_size " +
                              std::to_string(in.max_batch));
      require_finite(obs, std::size_t(n) * in.obs_dim, "q_values: obs");
      require_finite(act, std::size_t(n) * in.action_dim, "q_values: action");
      in.obj->critic_values(n, obs, act, q_out);
    });
  }
  static const void *get_extension(const vmfer_algorithm_t *self,
                                   const char *id) {
    static const vmfer_algorithm_feedback_t feedback_table = {
        &fb_count, &fb_source, &fb_compute, &fb_update};
    static const vmfer_algorithm_critic_values_t values_table = {&q_values};
    auto &in = of(self);
    if (!id) return nullptr;
    try {
      if (const void *ext = in.obj->extension(id)) return ext;
    } catch (...) {
      return nullptr;
    }
    if (std::strcmp(id, VMFER_EXT_ALGORITHM_FEEDBACK) == 0)
      return in.ensemble ? &feedback_table : nullptr;
    if (std::strcmp(id, VMFER_EXT_ALGORITHM_CRITIC_VALUES) == 0)
      return in.critic_values ? &values_table : nullptr;
    return nullptr;
  }
  static int32_t save(const vmfer_algorithm_t *self,
                      const vmfer_ostream_t *out) {
    auto &in = of(self);
    return barrier(in.error, [&] {
      StateWriter w(out);
      in.obj->save(w);
    });
  }
  static int32_t load(const vmfer_algorithm_t *self,
                      const vmfer_istream_t *is) {
    auto &in = of(self);
    return barrier(in.error, [&] {
      StateReader r(is);
      in.obj->load(r);
    });
  }
  static void destroy(const vmfer_algorithm_t *self) { delete &of(self); }

  AlgorithmInstance(std::unique_ptr<Algorithm> o,
                    const vmfer_algorithm_setup_t &setup)
      : obj(std::move(o)),
        max_batch(setup.max_batch_size),
        action_dim(setup.action_dim),
        obs_dim(setup.obs_dim) {
    info = obj->info();
    require(info.num_critics >= 1 && info.critic_updates_per_step >= 1,
            "algorithm info: num_critics and critic_updates_per_step must "
            "be >= 1");
    ensemble = obj->has_action_gradients();
    if (ensemble) {
      const std::size_t K = info.num_critics;
      grads.assign(K * max_batch * action_dim, 0.0f);
      weights.assign(K * max_batch, 0.0f);
      grad_shape = {info.num_critics, action_dim};
      weight_shape = {info.num_critics, 0};
      sources[0] = {VMFER_FEEDBACK_ACTION_GRADIENTS, &grad_shape};
      sources[1] = {VMFER_FEEDBACK_ACTOR_WEIGHTS, &weight_shape};
      source_count = 2;
      actions = obj->actor_actions() != nullptr;
      if (actions) {
        action_shape = {action_dim};
        sources[source_count++] = {VMFER_FEEDBACK_ACTOR_ACTIONS, &action_shape};
      }
    }
    critic_values = obj->has_critic_values();
    c = {this,          &info_fn,       &last_error,
         &act,          &update_critic, &actor_update_due,
         &update_actor, &get_extension, &save,
         &load,         &destroy};
  }
};

}  // namespace detail

/// The C++ object behind a C instance that this library created (for the
/// functions of a plugin's own extension tables).
inline Algorithm &object_of(const vmfer_algorithm_t *algorithm) {
  return *detail::AlgorithmInstance::of(algorithm).obj;
}

}  // namespace vmfer::sdk
