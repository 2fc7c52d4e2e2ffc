// Learn: one gradient step. Its shape (host/trainer.hpp has the overview):
//
//   critic batch <- critic sampler          update_critic -> TD errors
//   if actor_update_due():
//     actor batch <- critic batch ("same") or the actor sampler, which may
//     ask for extra batches whose action gradients only refresh priorities
//     update_actor (with action gradients when a sampler consumes them)
#include <cmath>

#include "errors.hpp"
#include "stages.hpp"

namespace vmfer::host {

Learner::Learner(Run &run)
    : run_(run),
      critic_b_(uint32_t(run.settings.batch), run.alg_obs_dim, run.act_dim),
      actor_b_(uint32_t(run.settings.batch), run.alg_obs_dim, run.act_dim),
      td_(run.settings.batch),
      grads_(std::size_t(run.num_critics) * run.settings.batch * run.act_dim),
      driver_(run.settings.batch) {
  if (run.her)
    relabelled_slot_ = run.metrics.slot("replay/relabelled_fraction");
}

void Learner::gradient_step(double progress) {
  Run &r = run_;
  const uint32_t B = uint32_t(r.settings.batch);
  r.critic->sample(B, progress, critic_b_.slot.data(), critic_b_.weight.data());
  r.replay->gather(B, critic_b_.slot.data(), critic_b_.weight.data(),
                   critic_b_);
  if (r.her)
    r.metrics.add(relabelled_slot_,
                  double(r.her->relabel(critic_b_, B, *r.env)) / B);
  const vmfer_batch_t cb = critic_b_.view(B);
  const bool want_td = r.critic->wants(VMFER_FEEDBACK_TD_ERROR);
  r.alg->update_critic(cb, want_td ? td_.data() : nullptr);
  ++updates_;
  if (want_td) {
    for (uint32_t i = 0; i < B; ++i)
      if (!std::isfinite(td_[i]) || td_[i] < 0)
        throw RunError(
            r.alg->who().name() + ": update_critic returned TD error " +
            std::to_string(td_[i]) + " for sample " + std::to_string(i));
    vmfer_feedback_t fb{};
    fb.size = B;
    fb.kinds = VMFER_FEEDBACK_TD_ERROR;
    fb.slot = critic_b_.slot.data();
    fb.generation = critic_b_.generation.data();
    fb.td_error = td_.data();
    r.critic->update(fb);
  }
  if (r.alg->actor_update_due()) actor_update(cb, progress);
}

void Learner::feedback_gradients(SamplerHandle &s, const BatchBuffers &b,
                                 uint32_t n) {
  vmfer_feedback_t fb{};
  fb.size = n;
  fb.kinds = VMFER_FEEDBACK_ACTION_GRADIENTS;
  fb.slot = b.slot.data();
  fb.generation = b.generation.data();
  fb.action_gradients = grads_.data();
  fb.driver = driver_.data();
  fb.num_critics = run_.num_critics;
  fb.action_dim = run_.act_dim;
  s.update(fb);
}

void Learner::actor_update(const vmfer_batch_t &critic_batch, double progress) {
  Run &r = run_;
  const uint32_t B = uint32_t(r.settings.batch);
  ++actor_updates_;
  if (!r.actor) {
    // "same": the actor trains on the critic batch.
    if (r.critic->wants(VMFER_FEEDBACK_ACTION_GRADIENTS)) {
      r.alg->update_actor_with_gradients(critic_batch, grads_.data(),
                                         driver_.data());
      feedback_gradients(*r.critic, critic_b_, B);
    } else {
      r.alg->update_actor(critic_batch);
    }
    return;
  }
  const bool want_grads = r.actor->wants(VMFER_FEEDBACK_ACTION_GRADIENTS);
  const uint32_t draws = r.actor->info().batches_per_draw;
  for (uint32_t d = 0; d < draws; ++d) {
    r.actor->sample(B, progress, actor_b_.slot.data(), actor_b_.weight.data());
    r.replay->gather(B, actor_b_.slot.data(), actor_b_.weight.data(), actor_b_);
    if (r.her) r.her->relabel(actor_b_, B, *r.env);
    const vmfer_batch_t ab = actor_b_.view(B);
    const bool last = d + 1 == draws;
    if (!want_grads) {
      if (last) r.alg->update_actor(ab);
      continue;
    }
    if (last)
      r.alg->update_actor_with_gradients(ab, grads_.data(), driver_.data());
    else
      r.alg->compute_gradients(ab, grads_.data(), driver_.data());
    feedback_gradients(*r.actor, actor_b_, B);
  }
}

void Learner::save(StateOut &out) const {
  out.put(updates_);
  out.put(actor_updates_);
}

void Learner::load(StateIn &in) {
  updates_ = in.get<uint64_t>();
  actor_updates_ = in.get<uint64_t>();
}

}  // namespace vmfer::host
