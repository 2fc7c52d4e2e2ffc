// check/env_bad_calls.cpp -- a fixed-seed sequence of calls with bad
// arguments to a fresh environment instance, each of which the contract
// refuses; after each, the instance must still step.
#include <functional>

#include "check/env.hpp"

namespace vmfer::host::check {

namespace {

/// One fresh instance, its buffers and the seeded draws of the calls.
struct EnvBadCalls {
  EnvBadCalls(EnvCase &c)
      : env(c.p, c.params, c.svc),
        e(env.raw()),
        spec(env.spec()),
        a(spec.action_dim),
        obs(spec.obs_dim),
        refuse(c.suite, e),
        suite(c.suite) {
    for (uint32_t j = 0; j < spec.action_dim; ++j)
      a[j] = 0.5f * (spec.action_low[j] + spec.action_high[j]);
    render = static_cast<const vmfer_env_render_t *>(
        e->get_extension(e, VMFER_EXT_ENV_RENDER));
    ri = render && render->info && render->render ? render->info(e) : nullptr;
  }
  EnvHandle env;
  const vmfer_env_t *e;
  const vmfer_env_spec_t &spec;
  std::vector<float> a, obs;
  vmfer_step_result_t r{};
  const vmfer_env_render_t *render = nullptr;
  const vmfer_env_render_info_t *ri = nullptr;
  std::vector<uint8_t> frame = std::vector<uint8_t>(std::size_t(8) * 8 * 3);
  Refuser<vmfer_env_t> refuse;
  Suite &suite;
  Draw draw{0x656e76};

  void before_first_reset();
  void non_finite_action();
  void render_null_buffer();
  void render_size_zero();
  void render_above_maximum();
  void still_steps(int round);
};

void EnvBadCalls::before_first_reset() {
  refuse("step before the first reset", VMFER_ERROR_INVALID_STATE,
         [&] { return e->step(e, a.data(), obs.data(), &r); });
  if (const vmfer_env_goal_t *goal = env.goal()) {
    std::vector<float> g(2 * std::size_t(spec.goal_dim));
    refuse("goals before the first reset", VMFER_ERROR_INVALID_STATE,
           [&] { return goal->goals(e, g.data(), g.data() + spec.goal_dim); });
  }
  if (ri)
    refuse("render before the first reset", kAnyError,
           [&] { return render->render(e, 8, 8, frame.data()); });
}

void EnvBadCalls::non_finite_action() {
  const uint32_t j = draw.below(spec.action_dim);
  const float keep = a[j], bad = draw.non_finite();
  a[j] = bad;
  refuse("step with action[" + std::to_string(j) + "] = " + str(bad),
         VMFER_ERROR_NOT_FINITE,
         [&] { return e->step(e, a.data(), obs.data(), &r); });
  a[j] = keep;
}

void EnvBadCalls::render_null_buffer() {
  refuse("render into a NULL buffer", VMFER_ERROR_INVALID_ARGUMENT,
         [&] { return render->render(e, 8, 8, nullptr); });
}

void EnvBadCalls::render_size_zero() {
  const bool width = draw.below(2) == 0;
  refuse(std::string("render with a ") + (width ? "width" : "height") + " of 0",
         VMFER_ERROR_INVALID_ARGUMENT, [&] {
           return render->render(e, width ? 0 : 8, width ? 8 : 0, frame.data());
         });
}

/// One pixel wider or higher than the maximum.
void EnvBadCalls::render_above_maximum() {
  const bool width = draw.below(2) == 0;
  const uint64_t w = width ? uint64_t(ri->max_width) + 1 : 1;
  const uint64_t h = width ? 1 : uint64_t(ri->max_height) + 1;
  if (w * h * 3 > (uint64_t(64) << 20) || w > UINT32_MAX || h > UINT32_MAX)
    return;
  std::vector<uint8_t> big(w * h * 3);
  refuse(std::string("render ") + (width ? "wider" : "higher") +
             " than the info's maximum",
         VMFER_ERROR_INVALID_ARGUMENT, [&] {
           return render->render(e, uint32_t(w), uint32_t(h), big.data());
         });
}

/// Still usable: a good step, and a new episode when one ends.
void EnvBadCalls::still_steps(int round) {
  suite.call("step after a refused call");
  EXPECT(e->step(e, a.data(), obs.data(), &r) == VMFER_OK,
         "step fails after a refused call: " + err(e->last_error(e)));
  if (r.terminated || r.truncated) {
    suite.call("reset after a refused call");
    EXPECT(e->reset(e, uint64_t(round) + 2, obs.data()) == VMFER_OK,
           "reset fails after a refused call: " + err(e->last_error(e)));
  }
}

}  // namespace

void check_env_bad_calls(EnvCase &c) {
  c.suite.run(c.who + "bad arguments are refused with a message (seeded calls)",
              [&] {
                EnvBadCalls b(c);
                b.before_first_reset();
                c.suite.call("reset");
                EXPECT(b.e->reset(b.e, 1, b.obs.data()) == VMFER_OK,
                       "reset failed: " + err(b.e->last_error(b.e)));
                for (int round = 0; round < 64; ++round) {
                  switch (b.ri ? b.draw.below(4) : 0) {
                    case 0:
                      b.non_finite_action();
                      break;
                    case 1:
                      b.render_null_buffer();
                      break;
                    case 2:
                      b.render_size_zero();
                      break;
                    default:
                      b.render_above_maximum();
                  }
                  b.still_steps(round);
                }
              });
}

}  // namespace vmfer::host::check
