// Evaluate: the deterministic policy on a separate environment instance, on
// the same fixed set of seeded episodes every time.
#include <algorithm>
#include <cmath>

#include "train/stages.hpp"

namespace vmfer::host {

Evaluator::Evaluator(Run &run)
    : run_(run),
      obs_(run.obs_dim),
      alg_obs_(run.alg_obs_dim),
      action_(run.act_dim),
      achieved_(run.goal_dim),
      desired_(run.goal_dim) {}

Evaluation Evaluator::evaluate(uint64_t step) {
  Run &r = run_;
  EnvHandle &env = *r.eval_env;
  const uint64_t max_len = 100 * uint64_t(env.spec().max_episode_steps);
  std::vector<double> returns;
  double length_sum = 0, successes = 0;
  for (uint64_t e = 0; e < r.settings.eval_episodes; ++e) {
    env.reset(derive(r.settings.seed, kEvalEpisode, e), obs_.data());
    r.observe(obs_.data(), env, alg_obs_.data(), achieved_.data(),
              desired_.data());
    double ret = 0;
    uint64_t len = 0;
    for (;;) {
      r.alg->act(1, alg_obs_.data(), true, action_.data());
      const vmfer_step_result_t res = env.step(action_.data(), obs_.data());
      r.check_step(env, obs_.data(), res.reward, step);
      r.observe(obs_.data(), env, alg_obs_.data(), achieved_.data(),
                desired_.data());
      ret += res.reward;
      ++len;
      if (res.terminated || res.truncated || len >= max_len) break;
    }
    if (r.goal_dim) {
      float s = 0;
      env.is_success(1, achieved_.data(), desired_.data(), &s);
      successes += s;
    }
    returns.push_back(ret);
    length_sum += double(len);
  }
  Evaluation ev;
  ev.step = step;
  ev.episodes = returns.size();
  if (returns.empty()) return ev;
  const double n = double(returns.size());
  for (double x : returns) ev.mean += x / n;
  double var = 0;
  for (double x : returns) var += (x - ev.mean) * (x - ev.mean) / n;
  ev.std = std::sqrt(var);
  const auto [mn, mx] = std::minmax_element(returns.begin(), returns.end());
  ev.min = *mn;
  ev.max = *mx;
  ev.length_mean = length_sum / n;
  ev.success_rate = successes / n;
  return ev;
}

}  // namespace vmfer::host
