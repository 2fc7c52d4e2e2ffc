// check/env.cpp -- the basic contract of an environment plugin: reset,
// episodes, refused steps, seeding, independent instances, save and load,
// the goal extension; then the render extension, the bad calls, memory and
// a short training run.
#include "check/env.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

#include "check/training.hpp"
#include "core/streams.hpp"

namespace vmfer::host::check {

EnvCase::EnvCase(Suite &suite_, const Plugin &p_, const ResolvedParams &params_,
                 Services &svc_, EnvHandle &env_)
    : suite(suite_),
      p(p_),
      params(params_),
      svc(svc_),
      who("env " + p_.id + ": "),
      env(env_),
      e(env_.raw()),
      spec(env_.spec()),
      a(spec.action_dim),
      obs(spec.obs_dim) {}

void EnvCase::mid_action(uint64_t t) {
  for (uint32_t j = 0; j < spec.action_dim; ++j) {
    const double u = 0.5 + 0.4 * std::sin(double(t) * 0.7 + j);
    a[j] = float(spec.action_low[j] +
                 u * (spec.action_high[j] - spec.action_low[j]));
  }
}

std::vector<double> EnvCase::trajectory(uint64_t seed, uint32_t steps) {
  std::vector<double> out;
  EXPECT(e->reset(e, seed, obs.data()) == VMFER_OK,
         "reset failed: " + err(e->last_error(e)));
  out.insert(out.end(), obs.begin(), obs.end());
  for (uint32_t t = 0; t < steps; ++t) {
    mid_action(t);
    vmfer_step_result_t r{};
    EXPECT(e->step(e, a.data(), obs.data(), &r) == VMFER_OK,
           "step failed: " + err(e->last_error(e)));
    out.insert(out.end(), obs.begin(), obs.end());
    out.push_back(r.reward);
    if (r.terminated || r.truncated) break;
  }
  return out;
}

namespace {

void reset_is_finite(EnvCase &c) {
  c.suite.run(c.who + "reset writes a finite observation", [&] {
    const vmfer_env_t *e = c.e;
    std::fill(c.obs.begin(), c.obs.end(),
              std::numeric_limits<float>::quiet_NaN());
    EXPECT(e->reset(e, 7, c.obs.data()) == VMFER_OK,
           "reset failed: " + err(e->last_error(e)));
    EXPECT(finite(c.obs),
           "observation has entries that were not written or not finite");
  });
}

void episode_ends(EnvCase &c) {
  c.suite.run(
      c.who + "an episode ends by max_episode_steps with finite outcomes", [&] {
        const vmfer_env_t *e = c.e;
        EXPECT(e->reset(e, 11, c.obs.data()) == VMFER_OK, "reset failed");
        for (uint32_t t = 0;; ++t) {
          EXPECT(t < c.spec.max_episode_steps,
                 "no episode end after max_episode_steps steps");
          c.mid_action(t);
          vmfer_step_result_t r{};
          r.terminated = r.truncated = -1;
          EXPECT(e->step(e, c.a.data(), c.obs.data(), &r) == VMFER_OK,
                 "step " + std::to_string(t) +
                     " failed: " + err(e->last_error(e)));
          EXPECT(finite(c.obs) && std::isfinite(r.reward),
                 "non-finite observation or reward");
          EXPECT((r.terminated == 0 || r.terminated == 1) &&
                     (r.truncated == 0 || r.truncated == 1),
                 "terminated/truncated are not 0 or 1");
          if (r.terminated || r.truncated) break;
        }
      });
}

void step_after_end_refused(EnvCase &c) {
  c.suite.run(c.who + "step after the end of an episode is refused", [&] {
    const vmfer_env_t *e = c.e;
    vmfer_step_result_t r{};
    const int32_t st = e->step(e, c.a.data(), c.obs.data(), &r);
    EXPECT(st != VMFER_OK, "step succeeded after the episode ended");
    EXPECT(e->last_error(e) && e->last_error(e)[0], "no last_error message");
  });
}

void non_finite_action_refused(EnvCase &c) {
  c.suite.run(c.who + "a non-finite action is refused with a message", [&] {
    const vmfer_env_t *e = c.e;
    EXPECT(e->reset(e, 3, c.obs.data()) == VMFER_OK, "reset failed");
    std::vector<float> bad(c.spec.action_dim, 0.0f);
    bad[0] = std::numeric_limits<float>::quiet_NaN();
    vmfer_step_result_t r{};
    EXPECT(e->step(e, bad.data(), c.obs.data(), &r) != VMFER_OK,
           "NaN action accepted");
    EXPECT(e->last_error(e) && e->last_error(e)[0], "no last_error message");
  });
}

void same_seed_same_trajectory(EnvCase &c) {
  c.suite.run(c.who + "the same seed gives the same trajectory", [&] {
    const uint32_t n = std::min<uint32_t>(c.spec.max_episode_steps, 50);
    EXPECT(c.trajectory(42, n) == c.trajectory(42, n),
           "two runs from reset(42) differ");
  });
}

/// The trajectory from reset(42) with a second instance stepped in between
/// (another seed, other actions).
std::vector<double> interleaved(EnvCase &c, uint32_t n) {
  // The host keeps several instances of one plugin alive at once (the
  // training and the evaluation environment): each must own its state.
  const vmfer_env_t *e = c.e;
  EnvHandle other_handle(c.p, c.params, c.svc);
  const vmfer_env_t *o = other_handle.raw();
  std::vector<float> obs_o(c.spec.obs_dim);
  EXPECT(e->reset(e, 42, c.obs.data()) == VMFER_OK, "reset failed");
  EXPECT(o->reset(o, 43, obs_o.data()) == VMFER_OK,
         "reset of the second instance failed");
  std::vector<double> mine(c.obs.begin(), c.obs.end());
  bool done = false, other_done = false;
  for (uint32_t t = 0; t < n && !done; ++t) {
    c.mid_action(t);
    vmfer_step_result_t r{};
    EXPECT(e->step(e, c.a.data(), c.obs.data(), &r) == VMFER_OK, "step failed");
    mine.insert(mine.end(), c.obs.begin(), c.obs.end());
    mine.push_back(r.reward);
    done = r.terminated || r.truncated;
    if (other_done) {
      EXPECT(o->reset(o, 44 + t, obs_o.data()) == VMFER_OK,
             "reset of the second instance failed");
      other_done = false;
      continue;
    }
    // The other instance takes a different action in a different episode.
    c.mid_action(t + 17);
    vmfer_step_result_t q{};
    EXPECT(o->step(o, c.a.data(), obs_o.data(), &q) == VMFER_OK,
           "step of the second instance failed");
    other_done = q.terminated || q.truncated;
  }
  return mine;
}

void instances_independent(EnvCase &c) {
  c.suite.run(
      c.who + "two live instances stepped in turn do not interfere", [&] {
        const uint32_t n = std::min<uint32_t>(c.spec.max_episode_steps, 50);
        const auto alone = c.trajectory(42, n);
        EXPECT(interleaved(c, n) == alone,
               "the trajectory from reset(42) changes when a second instance "
               "is stepped in between: instances share state");
      });
}

/// Up to five steps from the current state: observations and rewards.
std::vector<double> rest_of_episode(EnvCase &c) {
  const vmfer_env_t *e = c.e;
  std::vector<double> v;
  for (uint32_t t = 1; t < 6; ++t) {
    c.mid_action(t);
    vmfer_step_result_t q{};
    if (e->step(e, c.a.data(), c.obs.data(), &q) != VMFER_OK) break;
    v.insert(v.end(), c.obs.begin(), c.obs.end());
    v.push_back(q.reward);
    if (q.terminated || q.truncated) break;
  }
  return v;
}

void save_load_resumes(EnvCase &c) {
  c.suite.run(c.who + "save then load resumes identically", [&] {
    const vmfer_env_t *e = c.e;
    EXPECT(e->reset(e, 5, c.obs.data()) == VMFER_OK, "reset failed");
    c.mid_action(0);
    vmfer_step_result_t r{};
    EXPECT(e->step(e, c.a.data(), c.obs.data(), &r) == VMFER_OK, "step failed");
    MemoryOStream out;
    const int32_t st = e->save(e, out.c());
    if (st == VMFER_ERROR_UNSUPPORTED) throw Skip("save is unsupported");
    EXPECT(st == VMFER_OK, "save failed: " + err(e->last_error(e)));
    const auto first = rest_of_episode(c);
    MemoryIStream in(out.bytes());
    EXPECT(e->load(e, in.c()) == VMFER_OK,
           "load failed: " + err(e->last_error(e)));
    EXPECT(rest_of_episode(c) == first, "the trajectory after load differs");
    const std::vector<uint8_t> junk = {1, 2, 3};
    MemoryIStream bad(junk);
    EXPECT(e->load(e, bad.c()) != VMFER_OK, "load accepted a foreign blob");
  });
}

void compute_reward_agrees(EnvCase &c) {
  c.suite.run(c.who + "compute_reward agrees with the step reward", [&] {
    const vmfer_env_t *e = c.e;
    const uint32_t g = c.spec.goal_dim;
    std::vector<float> ach(g), des(g);
    EXPECT(e->reset(e, 9, c.obs.data()) == VMFER_OK, "reset failed");
    for (uint32_t t = 0; t < 10; ++t) {
      c.mid_action(t);
      vmfer_step_result_t r{};
      EXPECT(e->step(e, c.a.data(), c.obs.data(), &r) == VMFER_OK,
             "step failed");
      c.env.goals(ach.data(), des.data());
      float rew = 0;
      c.env.compute_reward(1, ach.data(), des.data(), &rew);
      EXPECT(std::fabs(rew - r.reward) <= 1e-5 * (1 + std::fabs(r.reward)),
             "compute_reward " + std::to_string(rew) + " != step reward " +
                 std::to_string(r.reward));
      if (r.terminated || r.truncated) break;
    }
  });
}

}  // namespace

void check_env(Suite &suite, const Plugin &p, Services &svc, HostRunner &host) {
  const ResolvedParams params = defaults(p);
  std::unique_ptr<EnvHandle> env;
  const std::string who = "env " + p.id + ": ";
  suite.run(who + "creates with default parameters and a valid spec",
            [&] { env = std::make_unique<EnvHandle>(p, params, svc); });
  if (!env) return;
  EnvCase c(suite, p, params, svc, *env);
  reset_is_finite(c);
  episode_ends(c);
  step_after_end_refused(c);
  non_finite_action_refused(c);
  same_seed_same_trajectory(c);
  instances_independent(c);
  save_load_resumes(c);
  if (env->goal()) compute_reward_agrees(c);
  const auto *render = static_cast<const vmfer_env_render_t *>(
      c.e->get_extension(c.e, VMFER_EXT_ENV_RENDER));
  if (render) check_env_render(c, *render);
  check_env_bad_calls(c);
  check_memory(suite, who, [&] { EnvHandle again(p, params, svc); });
  check_training(suite, who, host, p, [&](const auto &) {
    return TrainingPlan{part("env", p.id) + part("algorithm", "random"),
                        {"algorithm random", "sampler uniform"}};
  });
}

}  // namespace vmfer::host::check
