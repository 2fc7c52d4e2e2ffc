/*
 * vmfer/feedback/actor-actions.h -- the actions at which the actor loss was
 * evaluated: "vmfer.feedback.actor-actions/1".
 *
 * The action gradients of an actor batch (vmfer/feedback/action-gradients.h)
 * are taken at a_i, the action of the actor loss for sample i: TD3's
 * mu(s_i), SAC's and REDQ's reparameterised sample. This kind reports those
 * a_i, so that whoever reads the gradients knows where they apply: a tool
 * can check them against differences of the critics' values
 * (vmfer/ext/algorithm-critic-values.h, as `vmfer check` does), a sampler
 * can relate them to the stored actions. A producer that offers it also
 * offers the action gradients, and delivers both in the same update().
 */
#ifndef VMFER_FEEDBACK_ACTOR_ACTIONS_H
#define VMFER_FEEDBACK_ACTOR_ACTIONS_H

#include <stdint.h>

#include "../feedback.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Kind id. */
#define VMFER_FEEDBACK_ACTOR_ACTIONS "vmfer.feedback.actor-actions/1"

/* The shape, fixed for an algorithm instance. Producer-owned. */
typedef struct vmfer_feedback_actor_actions_shape {
  /* Action size d, >= 1 (the algorithm setup's action_dim). */
  uint32_t action_dim;
} vmfer_feedback_actor_actions_shape_t;

/* The block. Producer-owned; valid during update(). */
typedef struct vmfer_feedback_actor_actions {
  /* d, as in the shape. */
  uint32_t action_dim;
  /* Must be zero. */
  uint32_t reserved;
  /* size x action_dim finite floats, sample-major: a_i starts at
   * i * action_dim (size = vmfer_feedback.size). Each a_i is the action at
   * which the action gradients of the same call were taken, inside the
   * action box (within float rounding). Never NULL. */
  const float *actions;
} vmfer_feedback_actor_actions_t;

#ifdef __cplusplus
}
#endif

#endif /* VMFER_FEEDBACK_ACTOR_ACTIONS_H */
