// Set-up: the settings and every plugin instance of a run.
#include <algorithm>
#include <cmath>

#include "core/errors.hpp"
#include "train/stages.hpp"

namespace vmfer::host {

Settings::Settings(const Config &c)
    : seed(uint64_t(c.run.integer("seed"))),
      steps(uint64_t(c.run.integer("steps"))),
      warmup(uint64_t(c.run.integer("warmup_steps"))),
      batch(uint64_t(c.run.integer("batch_size"))),
      eval_every(uint64_t(c.run.integer("eval_every"))),
      eval_episodes(uint64_t(c.run.integer("eval_episodes"))),
      log_every(uint64_t(c.run.integer("log_every"))),
      checkpoint_every(uint64_t(c.run.integer("checkpoint_every"))),
      capacity(
          std::min<uint64_t>(uint64_t(c.replay.integer("capacity")), steps)) {}

Run::Run(const Config &c) : cfg(c), settings(c) {
  // Configurations that would run and learn nothing are refused; doubtful
  // ones are warned about (in log.txt too, once it opens).
  if (settings.warmup >= settings.steps)
    throw ConfigError(
        "run.warmup_steps = " + std::to_string(settings.warmup) +
        " is not below run.steps = " + std::to_string(settings.steps) +
        ": the run would make no update; lower run.warmup_steps (for a "
        "random-policy run use algorithm.plugin = \"random\")");
  if (settings.capacity < settings.batch)
    log.write(VMFER_LOG_WARNING, "",
              "the replay holds " + std::to_string(settings.capacity) +
                  " transitions, fewer than run.batch_size = " +
                  std::to_string(settings.batch) +
                  ": every batch repeats transitions");
  if (settings.eval_every > settings.steps && settings.eval_episodes > 0)
    log.write(VMFER_LOG_WARNING, "",
              "run.eval_every = " + std::to_string(settings.eval_every) +
                  " exceeds run.steps: the policy is evaluated only at the "
                  "end");
  env = std::make_unique<EnvHandle>(*cfg.env.plugin, cfg.env.params, env_svc);
  eval_env =
      std::make_unique<EnvHandle>(*cfg.env.plugin, cfg.env.params, eval_svc);
  const vmfer_env_spec_t &spec = env->spec();
  obs_dim = spec.obs_dim;
  act_dim = spec.action_dim;
  goal_dim = spec.goal_dim;
  alg_obs_dim = obs_dim + goal_dim;

  const uint32_t B = uint32_t(settings.batch);
  alg = std::make_unique<AlgorithmHandle>(*cfg.algorithm.plugin,
                                          cfg.algorithm.params,
                                          algorithm_setup(cfg, spec), alg_svc);
  num_critics = alg->info().num_critics;
  const int64_t ups = cfg.run.integer("updates_per_step");
  updates_per_step =
      ups > 0 ? uint32_t(ups) : alg->info().critic_updates_per_step;

  // The feedback each stream delivers (vmfer/feedback.h): the critic stream
  // has the host's TD errors, and the algorithm's kinds when the actor
  // trains on the critic batch; the actor stream has the algorithm's kinds.
  std::vector<vmfer_feedback_source_t> from_alg, critic_sources;
  for (const auto &src : alg->feedback_sources())
    from_alg.push_back({src.kind.c_str(), src.shape});
  critic_sources.push_back({VMFER_FEEDBACK_TD_ERROR, nullptr});
  if (cfg.actor_same())
    critic_sources.insert(critic_sources.end(), from_alg.begin(),
                          from_alg.end());
  vmfer_sampler_setup_t ss{};
  ss.capacity = settings.capacity;
  ss.max_batch_size = B;
  ss.source_count = uint32_t(critic_sources.size());
  ss.sources = critic_sources.data();
  ss.seed = derive(settings.seed, kCriticSampler);
  critic = std::make_unique<SamplerHandle>(*cfg.critic_sampler.plugin,
                                           cfg.critic_sampler.params, ss,
                                           critic_svc, "critic_sampler");
  if (!cfg.actor_same()) {
    ss.source_count = uint32_t(from_alg.size());
    ss.sources = from_alg.empty() ? nullptr : from_alg.data();
    ss.seed = derive(settings.seed, kActorSampler);
    actor = std::make_unique<SamplerHandle>(*cfg.actor_sampler.plugin,
                                            cfg.actor_sampler.params, ss,
                                            actor_svc, "actor_sampler");
  }

  replay = std::make_unique<Replay>(settings.capacity, alg_obs_dim, act_dim);
  if (cfg.replay.string("her") != "off") {
    if (!goal_dim)
      throw ConfigError("replay.her = \"" + cfg.replay.string("her") +
                        "\" needs a goal-conditioned environment; " +
                        env->who().name() + " has no goals");
    her = std::make_unique<Hindsight>(settings.capacity, obs_dim, goal_dim,
                                      cfg.replay.real("her_k"),
                                      derive(settings.seed, kHindsight));
  }
}

void Run::observe(const float *obs, EnvHandle &e, float *alg_obs,
                  float *achieved, float *desired) const {
  std::copy_n(obs, obs_dim, alg_obs);
  if (!goal_dim) return;
  e.goals(achieved, desired);
  std::copy_n(desired, goal_dim, alg_obs + obs_dim);
}

void Run::check_step(const EnvHandle &e, const float *obs, double reward,
                     uint64_t step) const {
  for (uint32_t i = 0; i < obs_dim; ++i)
    if (!std::isfinite(obs[i]))
      throw RunError(e.who().name() + " returned a non-finite observation[" +
                     std::to_string(i) + "] = " + std::to_string(obs[i]) +
                     " at step " + std::to_string(step));
  if (!std::isfinite(reward))
    throw RunError(e.who().name() + " returned a non-finite reward (" +
                   std::to_string(reward) + ") at step " +
                   std::to_string(step));
}

}  // namespace vmfer::host
