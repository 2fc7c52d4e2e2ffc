// Collect: act, step the training environment, store the transition.
#include "core/errors.hpp"
#include "train/stages.hpp"

namespace vmfer::host {

Collector::Collector(Run &run)
    : run_(run),
      warm_(derive(run.settings.seed, kWarmup)),
      obs_(run.obs_dim),
      alg_obs_(run.alg_obs_dim),
      next_obs_(run.obs_dim),
      next_alg_obs_(run.alg_obs_dim),
      action_(run.act_dim),
      achieved_(run.goal_dim),
      desired_(run.goal_dim) {}

void Collector::start() {
  run_.env->reset(derive(run_.settings.seed, kTrainEpisode, episode_),
                  obs_.data());
  run_.observe(obs_.data(), *run_.env, alg_obs_.data(), achieved_.data(),
               desired_.data());
}

EpisodeEnd Collector::step(uint64_t step) {
  Run &r = run_;
  const vmfer_env_spec_t &spec = r.env->spec();
  // Uniformly random actions during warm-up, the behaviour policy after.
  if (step < r.settings.warmup) {
    for (uint32_t j = 0; j < r.act_dim; ++j) {
      const double lo = spec.action_low[j], hi = spec.action_high[j];
      action_[j] = float(lo + (hi - lo) * warm_.uniform());
    }
  } else {
    r.alg->act(1, alg_obs_.data(), false, action_.data());
  }
  const vmfer_step_result_t res = r.env->step(action_.data(), next_obs_.data());
  r.check_step(*r.env, next_obs_.data(), res.reward, step + 1);
  r.observe(next_obs_.data(), *r.env, next_alg_obs_.data(), achieved_.data(),
            desired_.data());
  const uint64_t slot =
      r.replay->add(alg_obs_.data(), action_.data(), float(res.reward),
                    next_alg_obs_.data(), res.terminated != 0);
  if (r.her) r.her->on_add(slot, episode_, achieved_.data());
  const uint64_t gen = r.replay->generation(slot);
  r.critic->insert(1, &slot, &gen);
  if (r.actor) r.actor->insert(1, &slot, &gen);

  episode_return_ += res.reward;
  EpisodeEnd end;
  if (res.terminated || res.truncated) {
    end.ended = true;
    end.episode_return = episode_return_;
    if (r.goal_dim) {
      float success = 0;
      r.env->is_success(1, achieved_.data(), desired_.data(), &success);
      end.success = success;
    }
    episode_return_ = 0;
    ++episode_;
    start();
  } else {
    std::swap(obs_, next_obs_);
    std::swap(alg_obs_, next_alg_obs_);
  }
  return end;
}

void Collector::save(StateOut &out) const {
  out.put(warm_.state());
  out.put(episode_);
  out.put(episode_return_);
  out.put_vector(obs_);
  out.put_vector(alg_obs_);
}

void Collector::load(StateIn &in) {
  warm_.set_state(in.get<uint64_t>());
  episode_ = in.get<uint64_t>();
  episode_return_ = in.get<double>();
  obs_ = in.get_vector<float>();
  alg_obs_ = in.get_vector<float>();
  if (obs_.size() != run_.obs_dim || alg_obs_.size() != run_.alg_obs_dim)
    throw RunError("checkpoint: the saved observation has the wrong size");
}

}  // namespace vmfer::host
