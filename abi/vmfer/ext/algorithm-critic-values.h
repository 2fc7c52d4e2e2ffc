/*
 * vmfer/ext/algorithm-critic-values.h -- what the critics say about given
 * actions: "vmfer.algorithm.critic-values/1".
 *
 * An algorithm with critics offers this extension so that a tool can read
 * the critics' values without training anything. `vmfer check` takes central
 * differences of Q_k(s, a) around the actions of an actor batch
 * (vmfer/feedback/actor-actions.h) and compares them with the action
 * gradients of the same batch (vmfer/feedback/action-gradients.h); an
 * analysis can map the critics over the action box. The host does not call
 * it while it trains.
 *
 * Named like the other extensions, by the kind of plugin that offers it.
 * ABI 1.0 published it as vmfer/ext/critic-values.h, which stays and only
 * includes this header.
 */
#ifndef VMFER_EXT_ALGORITHM_CRITIC_VALUES_H
#define VMFER_EXT_ALGORITHM_CRITIC_VALUES_H

#include <stdint.h>

#include "../algorithm.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Extension id, for vmfer_algorithm.get_extension. */
#define VMFER_EXT_ALGORITHM_CRITIC_VALUES "vmfer.algorithm.critic-values/1"

/* The extension's table. Plugin-owned; valid until the instance's
 * destroy(). */
typedef struct vmfer_algorithm_critic_values {
  /* Writes Q_k(s_i, a_i) of every critic k < K (info()->num_critics, the
   * critics themselves, not their target networks) for n pairs: obs holds
   * n x obs_dim floats and action n x action_dim floats, sample-major
   * (host-owned; an action may lie outside the action box). q_out
   * (host-owned) receives K x n floats, critic-major: Q_k(s_i, a_i) at
   * k * n + i. Read-only: changes nothing that a later call sees (networks,
   * optimisers, counters; the random generator does not advance), so save()
   * writes the same bytes before and after. Returns
   * VMFER_ERROR_INVALID_ARGUMENT for n outside 1 .. max_batch_size or a NULL
   * pointer, VMFER_ERROR_NOT_FINITE for a non-finite input.
   * [learner thread, after create] */
  int32_t (*q_values)(const vmfer_algorithm_t *algorithm, uint32_t n,
                      const float *obs, const float *action, float *q_out);
} vmfer_algorithm_critic_values_t;

#ifdef __cplusplus
}
#endif

#endif /* VMFER_EXT_ALGORITHM_CRITIC_VALUES_H */
