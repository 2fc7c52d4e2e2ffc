// check/env_render.cpp -- the render extension (vmfer.env.render/1). A
// machine that cannot render (VMFER_ERROR_UNSUPPORTED) skips the frame
// checks, with the plugin's reason.
#include <algorithm>
#include <cmath>

#include "check/env.hpp"

namespace vmfer::host::check {

namespace {

/// The frame size of the checks.
constexpr uint32_t kWidth = 64, kHeight = 48;

bool render_info_valid(EnvCase &c, const vmfer_env_render_t &render) {
  bool complete = false;
  c.suite.run(c.who + "the render extension is complete with valid info", [&] {
    EXPECT(render.info && render.render, "a NULL member");
    const vmfer_env_render_info_t *i = render.info(c.e);
    EXPECT(i != nullptr, "info() returned NULL");
    EXPECT(i->step_seconds > 0 && std::isfinite(i->step_seconds),
           "step_seconds is not finite and > 0");
    EXPECT(i->default_width >= 1 && i->default_height >= 1 &&
               i->default_width <= i->max_width &&
               i->default_height <= i->max_height,
           "the default size is not between 1 and the maximum");
    EXPECT(i->max_width >= kWidth && i->max_height >= kHeight,
           "the maximum size is below 64x48");
    complete = true;
  });
  return complete;
}

void render_refuses_bad_size(EnvCase &c, const vmfer_env_render_t &render) {
  c.suite.run(c.who + "render refuses a size of 0 and a NULL buffer", [&] {
    const vmfer_env_t *e = c.e;
    std::vector<float> obs(c.spec.obs_dim);
    std::vector<uint8_t> frame(kWidth * kHeight * 3);
    EXPECT(e->reset(e, 13, obs.data()) == VMFER_OK, "reset failed");
    EXPECT(render.render(e, 0, kHeight, frame.data()) ==
               VMFER_ERROR_INVALID_ARGUMENT,
           "a width of 0 was not refused with VMFER_ERROR_INVALID_ARGUMENT");
    EXPECT(e->last_error(e) && e->last_error(e)[0], "no last_error message");
    EXPECT(render.render(e, kWidth, kHeight, nullptr) ==
               VMFER_ERROR_INVALID_ARGUMENT,
           "a NULL rgb_out was not refused with VMFER_ERROR_INVALID_ARGUMENT");
  });
}

void render_repeats(EnvCase &c, const vmfer_env_render_t &render) {
  c.suite.run(c.who + "render draws the same frame for the same state", [&] {
    const vmfer_env_t *e = c.e;
    std::vector<float> obs(c.spec.obs_dim);
    std::vector<uint8_t> frame(kWidth * kHeight * 3),
        again(kWidth * kHeight * 3);
    EXPECT(e->reset(e, 13, obs.data()) == VMFER_OK, "reset failed");
    const int32_t st = render.render(e, kWidth, kHeight, frame.data());
    if (st == VMFER_ERROR_UNSUPPORTED)
      throw Skip("this machine cannot render: " + err(e->last_error(e)));
    EXPECT(st == VMFER_OK, std::string("render failed (") + status_name(st) +
                               "): " + err(e->last_error(e)));
    EXPECT(render.render(e, kWidth, kHeight, again.data()) == VMFER_OK,
           "the second render failed: " + err(e->last_error(e)));
    EXPECT(frame == again, "two frames of the same state differ");
  });
}

/// The trajectory from reset(21) with a frame drawn after reset and every
/// step; Skip when the machine cannot render.
std::vector<double> drawn_trajectory(EnvCase &c,
                                     const vmfer_env_render_t &render,
                                     uint32_t n) {
  const vmfer_env_t *e = c.e;
  const vmfer_env_spec_t &spec = c.spec;
  std::vector<float> obs(spec.obs_dim), a(spec.action_dim);
  std::vector<uint8_t> frame(kWidth * kHeight * 3);
  EXPECT(e->reset(e, 21, obs.data()) == VMFER_OK, "reset failed");
  const int32_t st = render.render(e, kWidth, kHeight, frame.data());
  if (st == VMFER_ERROR_UNSUPPORTED)
    throw Skip("this machine cannot render: " + err(e->last_error(e)));
  EXPECT(st == VMFER_OK, "render failed: " + err(e->last_error(e)));
  std::vector<double> drawn(obs.begin(), obs.end());
  for (uint32_t t = 0; t < n; ++t) {
    for (uint32_t j = 0; j < spec.action_dim; ++j) {
      const double u = 0.5 + 0.4 * std::sin(double(t) * 0.7 + j);
      a[j] = float(spec.action_low[j] +
                   u * (spec.action_high[j] - spec.action_low[j]));
    }
    vmfer_step_result_t r{};
    EXPECT(e->step(e, a.data(), obs.data(), &r) == VMFER_OK,
           "step failed: " + err(e->last_error(e)));
    EXPECT(render.render(e, kWidth, kHeight, frame.data()) == VMFER_OK,
           "render failed: " + err(e->last_error(e)));
    drawn.insert(drawn.end(), obs.begin(), obs.end());
    drawn.push_back(r.reward);
    if (r.terminated || r.truncated) break;
  }
  return drawn;
}

void render_keeps_trajectory(EnvCase &c, const vmfer_env_render_t &render) {
  c.suite.run(c.who + "rendering does not change the trajectory", [&] {
    const uint32_t n = std::min<uint32_t>(c.spec.max_episode_steps, 20);
    const std::vector<double> plain = c.trajectory(21, n);
    EXPECT(drawn_trajectory(c, render, n) == plain,
           "the trajectory differs when frames are drawn");
  });
}

}  // namespace

void check_env_render(EnvCase &c, const vmfer_env_render_t &render) {
  if (!render_info_valid(c, render)) return;
  render_refuses_bad_size(c, render);
  render_repeats(c, render);
  render_keeps_trajectory(c, render);
}

}  // namespace vmfer::host::check
