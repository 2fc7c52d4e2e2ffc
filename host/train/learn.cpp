// Learn: one gradient step. Its shape (host/trainer.hpp has the overview):
//
//   critic batch <- critic sampler          update_critic -> TD errors
//   if actor_update_due():
//     actor batch <- critic batch ("same") or the actor sampler, which may
//     ask for extra batches whose feedback only refreshes priorities
//     update_actor (with the algorithm's feedback when a sampler consumes it)
#include <algorithm>
#include <cmath>
#include <string>

#include "core/errors.hpp"
#include "train/stages.hpp"

namespace vmfer::host {

namespace {

/// The kinds of `s`'s feedback that the algorithm makes (all but the host's
/// TD errors), as C strings owned by the handle.
std::vector<const char *> algorithm_kinds(const SamplerHandle *s) {
  std::vector<const char *> out;
  if (!s) return out;
  for (const std::string &k : s->wanted())
    if (k != VMFER_FEEDBACK_TD_ERROR) out.push_back(k.c_str());
  return out;
}

}  // namespace

Learner::Learner(Run &run)
    : run_(run),
      critic_b_(uint32_t(run.settings.batch), run.alg_obs_dim, run.act_dim),
      actor_b_(uint32_t(run.settings.batch), run.alg_obs_dim, run.act_dim),
      td_(run.settings.batch),
      critic_kinds_(algorithm_kinds(run.critic.get())),
      actor_kinds_(algorithm_kinds(run.actor.get())),
      blocks_(std::max(critic_kinds_.size(), actor_kinds_.size())) {
  if (run.her)
    relabelled_slot_ = run.metrics.slot("replay/relabelled_fraction");
  // The ABI has no way to tell an algorithm how many critic updates an
  // environment step gets, and one designed for G > 1 of them (REDQ)
  // schedules its actor by counting its critic updates: with another count
  // per step its actor would train at another rate, without a word.
  const uint32_t designed = run.alg->info().critic_updates_per_step;
  if (designed > 1 && run.updates_per_step != designed)
    throw ConfigError(
        "run.updates_per_step = " + std::to_string(run.updates_per_step) +
        " does not fit " + run.alg->who().name() + ": it is made for " +
        std::to_string(designed) +
        " critic updates per environment step and schedules its actor by "
        "counting them, so its actor would train at " +
        std::to_string(run.updates_per_step) + "/" + std::to_string(designed) +
        " of its rate; leave run.updates_per_step at 0 (the algorithm's own) "
        "and set the algorithm's own update ratio instead (vmfer describe " +
        run.alg->who().id + ")");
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
    const vmfer_feedback_td_error_t td{td_.data()};
    const vmfer_feedback_block_t block{VMFER_FEEDBACK_TD_ERROR, &td};
    vmfer_feedback_t fb{};
    fb.size = B;
    fb.block_count = 1;
    fb.slot = critic_b_.slot.data();
    fb.generation = critic_b_.generation.data();
    fb.blocks = &block;
    r.critic->update(fb);
  }
  if (r.alg->actor_update_due()) actor_update(cb, progress);
}

void Learner::train_actor(SamplerHandle &s, const BatchBuffers &b,
                          const std::vector<const char *> &kinds,
                          const vmfer_batch_t &batch, bool train) {
  const uint32_t count = uint32_t(kinds.size());
  run_.alg->feedback(batch, count, kinds.data(), blocks_.data(), train);
  vmfer_feedback_t fb{};
  fb.size = batch.size;
  fb.block_count = count;
  fb.slot = b.slot.data();
  fb.generation = b.generation.data();
  fb.blocks = blocks_.data();
  s.update(fb);
}

void Learner::actor_update(const vmfer_batch_t &critic_batch, double progress) {
  Run &r = run_;
  const uint32_t B = uint32_t(r.settings.batch);
  ++actor_updates_;
  if (!r.actor) {
    // "same": the actor trains on the critic batch.
    if (!critic_kinds_.empty())
      train_actor(*r.critic, critic_b_, critic_kinds_, critic_batch, true);
    else
      r.alg->update_actor(critic_batch);
    return;
  }
  const uint32_t draws = r.actor->batches_per_draw();
  for (uint32_t d = 0; d < draws; ++d) {
    r.actor->sample(B, progress, actor_b_.slot.data(), actor_b_.weight.data());
    r.replay->gather(B, actor_b_.slot.data(), actor_b_.weight.data(), actor_b_);
    if (r.her) r.her->relabel(actor_b_, B, *r.env);
    const vmfer_batch_t ab = actor_b_.view(B);
    const bool last = d + 1 == draws;
    if (actor_kinds_.empty()) {
      if (last) r.alg->update_actor(ab);
      continue;
    }
    train_actor(*r.actor, actor_b_, actor_kinds_, ab, last);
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
