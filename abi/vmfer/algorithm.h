/*
 * vmfer/algorithm.h -- learning algorithms: "vmfer.algorithm/1".
 *
 * An algorithm owns its networks, optimisers and random generator; the host
 * owns the replay storage and decides what each update sees. One gradient
 * step is split so that the host can draw the critic batch and the actor
 * batch from different samplers:
 *
 *   for each of info()->critic_updates_per_step (or run.updates_per_step):
 *     update_critic(critic batch, td_error_out)    policy evaluation
 *     if actor_update_due(&due) == VMFER_OK and due:
 *       update_actor(actor batch)                  policy improvement
 *
 * actor_update_due() expresses the algorithm's own schedule (TD3's policy
 * delay, REDQ's one actor step per G critic steps); where the algorithm also
 * updates its target networks is its own business.
 *
 * Algorithms with an ensemble of critics expose the per-critic action
 * gradients that vMFER needs, and any other feedback for samplers, through
 * the feedback extension (vmfer/ext/algorithm-feedback.h); the critics'
 * values at given actions through the critic-values extension
 * (vmfer/ext/algorithm-critic-values.h).
 *
 * Instances: a host may create several live instances of one algorithm
 * plugin at once (`vmfer check` does); they share nothing through the
 * plugin but read-only data.
 *
 * Threads: the host calls one instance from one thread at a time (the
 * learner thread; in the current host that is also the control thread).
 */
#ifndef VMFER_ALGORITHM_H
#define VMFER_ALGORITHM_H

#include <stdint.h>

#include "batch.h"
#include "host.h"
#include "params.h"
#include "plugin.h"
#include "stream.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The factory id of algorithm plugins, for vmfer_entry.get_factory. */
#define VMFER_ALGORITHM_FACTORY_ID "vmfer.algorithm/1"

/* What the host tells an algorithm at create. Host-owned; valid only during
 * create(): the plugin copies what it keeps. */
typedef struct vmfer_algorithm_setup {
  /* Size of the observation the algorithm sees, >= 1 (for goal tasks the
   * observation with the desired goal appended). */
  uint32_t obs_dim;
  /* Size of an action, >= 1. */
  uint32_t action_dim;
  /* Lower bounds of the action box, action_dim finite floats. */
  const float *action_low;
  /* Upper bounds of the action box, action_dim finite floats. */
  const float *action_high;
  /* Largest n of any act() or update call; the plugin may preallocate for
   * it. >= 1. */
  uint32_t max_batch_size;
  /* Compute threads the plugin may use (e.g. its BLAS threads), >= 1. */
  uint32_t num_threads;
  /* Seed of the plugin's random generator (initialisation, noise). */
  uint64_t seed;
} vmfer_algorithm_setup_t;

/* Fixed facts about an instance. Plugin-owned; valid until destroy(). */
typedef struct vmfer_algorithm_info {
  /* Number of critics in the ensemble (K), >= 1. */
  uint32_t num_critics;
  /* Critic updates per environment step the algorithm is designed for
   * (1 for TD3 and SAC, G for REDQ), >= 1. The host uses it unless the
   * configuration sets run.updates_per_step. */
  uint32_t critic_updates_per_step;
} vmfer_algorithm_info_t;

/* An algorithm instance. Plugin-owned; valid from a successful create()
 * until destroy(). */
typedef struct vmfer_algorithm {
  /* Plugin-private data. The host never reads or writes it. */
  void *plugin_data;
  /* Returns the instance's fixed facts. Never NULL.
   * [thread-safe, after create] */
  const vmfer_algorithm_info_t *(*info)(const struct vmfer_algorithm *self);
  /* Returns the message of the last failed call, or "" if none. Plugin-owned,
   * valid until the next call on this instance. Never NULL.
   * [learner thread, after create] */
  const char *(*last_error)(const struct vmfer_algorithm *self);
  /* Chooses actions for n observations (n x obs_dim floats, sample-major,
   * host-owned) and writes n x action_dim floats inside the action box to
   * action_out (host-owned). deterministic = 1 asks for the evaluation
   * policy (no exploration noise, the mean action); 0 for the behaviour
   * policy. Returns VMFER_ERROR_NOT_FINITE for a non-finite observation.
   * [learner thread, after create] */
  int32_t (*act)(const struct vmfer_algorithm *self, uint32_t n,
                 const float *obs, int32_t deterministic, float *action_out);
  /* One gradient step of every critic on batch (policy evaluation), with the
   * batch's importance weights applied to the loss. When td_error_out is not
   * NULL, writes batch->size floats: the absolute TD error of each sample
   * before the step, averaged over the ensemble (PER's |delta|).
   * Returns VMFER_ERROR_NOT_FINITE for a non-finite value in the batch.
   * [learner thread, after create] */
  int32_t (*update_critic)(const struct vmfer_algorithm *self,
                           const vmfer_batch_t *batch, float *td_error_out);
  /* Writes 1 to *due_out (host-owned, never NULL) when an actor update
   * should follow the critic update that was just made, 0 otherwise. A
   * query: asked again before the next update_critic() (or after a load()
   * of a state saved at that point), it gives the same answer and changes
   * nothing.
   * Returns a status like every fallible call: a schedule that cannot be
   * evaluated fails the run with last_error() instead of silently stopping
   * actor training. [learner thread, after update_critic] */
  int32_t (*actor_update_due)(const struct vmfer_algorithm *self,
                              int32_t *due_out);
  /* One gradient step of the actor (policy improvement) on batch, plus
   * whatever the algorithm does with it (target updates, temperature).
   * Returns VMFER_ERROR_NOT_FINITE for a non-finite observation in the
   * batch. [learner thread, after create] */
  int32_t (*update_actor)(const struct vmfer_algorithm *self,
                          const vmfer_batch_t *batch);
  /* Looks up an extension by versioned id. Returns a plugin-owned table
   * valid until destroy(), or NULL when unsupported.
   * [thread-safe, after create] */
  const void *(*get_extension)(const struct vmfer_algorithm *self,
                               const char *id);
  /* Writes the complete state: networks, targets, optimiser moments,
   * counters, random generator, so that load() resumes bit-identically.
   * [learner thread, after create] */
  int32_t (*save)(const struct vmfer_algorithm *self,
                  const vmfer_ostream_t *out);
  /* Restores a state written by save() of the same plugin, parameters and
   * setup. Returns VMFER_ERROR_IO for a blob it cannot read.
   * [learner thread, after create] */
  int32_t (*load)(const struct vmfer_algorithm *self,
                  const vmfer_istream_t *in);
  /* Frees the instance. self is invalid afterwards.
   * [learner thread, after create; no other call in progress] */
  void (*destroy)(const struct vmfer_algorithm *self);
} vmfer_algorithm_t;

/* Creates algorithms. Plugin-owned; valid from init() until deinit(). */
typedef struct vmfer_algorithm_factory {
  /* Number of algorithm plugins this library offers.
   * [control thread, after init] */
  uint32_t (*count)(const struct vmfer_algorithm_factory *factory);
  /* Descriptor of plugin index (< count), or NULL out of range.
   * Plugin-owned, valid until deinit(). [control thread, after init] */
  const vmfer_plugin_desc_t *(*descriptor)(
      const struct vmfer_algorithm_factory *factory, uint32_t index);
  /* Creates an instance of plugin plugin_id for the given setup and resolved
   * params; host stays valid until destroy(). On success writes
   * *instance_out and returns VMFER_OK; on failure leaves it NULL and writes
   * a NUL-terminated message of at most error_size bytes to error
   * (host-owned). An id the factory does not offer is
   * VMFER_ERROR_INVALID_ARGUMENT. [control thread, after init] */
  int32_t (*create)(const struct vmfer_algorithm_factory *factory,
                    const char *plugin_id, const vmfer_algorithm_setup_t *setup,
                    const vmfer_params_t *params, const vmfer_host_t *host,
                    const vmfer_algorithm_t **instance_out, char *error,
                    uint32_t error_size);
} vmfer_algorithm_factory_t;

#ifdef __cplusplus
}
#endif

#endif /* VMFER_ALGORITHM_H */
