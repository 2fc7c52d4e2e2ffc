// The render extension (vmfer.env.render/1) of the MuJoCo tasks, through
// the library's C tables.
//
// Rendering needs OSMesa (libOSMesa.so.8, Debian's libosmesa6, installed by
// scripts/install-deps.sh). When this machine has it, every frame test
// renders for real; when it has not, they check instead that render()
// fails with VMFER_ERROR_UNSUPPORTED and a message that names OSMesa and
// the package, and say so in a warning: they never pass without checking.
#include <catch2/catch.hpp>

#include <dlfcn.h>

#include <cmath>
#include <set>
#include <string>
#include <vector>

#include "env_harness.hpp"

using harness::Bytes;
using harness::Env;
using harness::Library;
using harness::TestRng;

namespace {

const Library &lib() {
  static Library l("vmfer-mujoco-envs.so");
  return l;
}

const vmfer_env_render_t *render_ext(const Env &env) {
  return static_cast<const vmfer_env_render_t *>(
      env.raw()->get_extension(env.raw(), VMFER_EXT_ENV_RENDER));
}

/// Whether this machine can load OSMesa at all (then rendering must work).
bool machine_has_osmesa() {
  static const bool has = [] {
    void *h = dlopen("libOSMesa.so.8", RTLD_NOW | RTLD_LOCAL);
    return h != nullptr;  // kept open: the plugin opens it too
  }();
  return has;
}

struct Frame {
  uint32_t width = 0, height = 0;
  std::vector<uint8_t> rgb;
  const uint8_t *at(uint32_t x, uint32_t y) const {
    return rgb.data() + 3 * (std::size_t(y) * width + x);
  }
};

/// Renders env; on a machine without OSMesa checks the refusal and returns
/// false (the caller then stops), else requires success.
bool draw(Env &env, uint32_t w, uint32_t h, Frame &f) {
  const auto *ext = render_ext(env);
  REQUIRE(ext != nullptr);
  f.width = w;
  f.height = h;
  f.rgb.assign(std::size_t(w) * h * 3, 0);
  const int32_t st = ext->render(env.raw(), w, h, f.rgb.data());
  if (!machine_has_osmesa()) {
    CHECK(st == VMFER_ERROR_UNSUPPORTED);
    CHECK_THAT(env.error(), Catch::Contains("OSMesa") &&
                                Catch::Contains("apt-get install libosmesa6"));
    WARN(
        "this machine has no OSMesa (libOSMesa.so.8): rendering itself was "
        "not tested, only its refusal: "
        << env.error());
    return false;
  }
  INFO(env.error());
  REQUIRE(st == VMFER_OK);
  return true;
}

std::size_t distinct_colours(const Frame &f) {
  std::set<uint32_t> c;
  for (std::size_t i = 0; i + 2 < f.rgb.size(); i += 3)
    c.insert(uint32_t(f.rgb[i]) << 16 | uint32_t(f.rgb[i + 1]) << 8 |
             f.rgb[i + 2]);
  return c.size();
}

/// Pixels of the robots' colour (rgba 0.8 0.6 0.4, shaded: red above green
/// above blue, clearly).
std::size_t robot_pixels(const Frame &f) {
  std::size_t n = 0;
  for (std::size_t i = 0; i + 2 < f.rgb.size(); i += 3) {
    const int r = f.rgb[i], g = f.rgb[i + 1], b = f.rgb[i + 2];
    if (r > g + 15 && g > b + 15) ++n;
  }
  return n;
}

}  // namespace

TEST_CASE("every MuJoCo task offers the render extension with its step time",
          "[envs][render]") {
  const std::vector<std::pair<std::string, double>> tasks = {
      {"hopper", 0.008}, {"walker2d", 0.008}, {"halfcheetah", 0.05},
      {"ant", 0.05},     {"swimmer", 0.04},   {"humanoid", 0.015},
      {"reach", 0.04}};
  for (const auto &[id, dt] : tasks) {
    INFO(id);
    Env env(lib(), id);
    const auto *ext = render_ext(env);
    REQUIRE(ext != nullptr);
    REQUIRE(ext->info != nullptr);
    REQUIRE(ext->render != nullptr);
    const vmfer_env_render_info_t *info = ext->info(env.raw());
    REQUIRE(info != nullptr);
    CHECK(info->step_seconds == Approx(dt).epsilon(1e-12));
    CHECK(info->default_width == 480u);
    CHECK(info->default_height == 480u);
    CHECK(info->max_width == 2048u);
    CHECK(info->max_height == 2048u);
  }
}

TEST_CASE("render refuses bad arguments and a state before the first reset",
          "[envs][render]") {
  Env env(lib(), "hopper");
  const auto *ext = render_ext(env);
  REQUIRE(ext != nullptr);
  std::vector<uint8_t> rgb(64 * 48 * 3);
  CHECK(ext->render(env.raw(), 64, 48, rgb.data()) ==
        VMFER_ERROR_INVALID_STATE);
  CHECK_THAT(env.error(), Catch::Contains("before the first reset"));
  REQUIRE(env.reset(1) == VMFER_OK);
  CHECK(ext->render(env.raw(), 0, 48, rgb.data()) ==
        VMFER_ERROR_INVALID_ARGUMENT);
  CHECK_THAT(env.error(), Catch::Contains("0x48"));
  CHECK(ext->render(env.raw(), 64, 2049, rgb.data()) ==
        VMFER_ERROR_INVALID_ARGUMENT);
  CHECK_THAT(env.error(), Catch::Contains("2048x2048"));
  CHECK(ext->render(env.raw(), 64, 48, nullptr) ==
        VMFER_ERROR_INVALID_ARGUMENT);
  CHECK_THAT(env.error(), Catch::Contains("NULL"));
}

TEST_CASE("hopper renders a non-blank frame of the requested size",
          "[envs][render]") {
  Env env(lib(), "hopper");
  REQUIRE(env.reset(3) == VMFER_OK);
  Frame f;
  if (!draw(env, 320, 240, f)) return;
  CHECK(f.rgb.size() == 320u * 240u * 3u);
  CHECK(distinct_colours(f) > 100);
  // The hopper stands in the middle of the picture: robot-coloured pixels
  // in the central third, none in the outer sixths.
  std::size_t centre = 0, sides = 0;
  for (uint32_t y = 0; y < f.height; ++y)
    for (uint32_t x = 0; x < f.width; ++x) {
      const uint8_t *p = f.at(x, y);
      const bool robot = p[0] > p[1] + 15 && p[1] > p[2] + 15;
      if (!robot) continue;
      if (x > f.width / 3 && x < 2 * f.width / 3) ++centre;
      if (x < f.width / 6 || x > 5 * f.width / 6) ++sides;
    }
  CHECK(centre > 500);
  CHECK(sides == 0);
  // The top row is the sky (black), the bottom row the lit floor: the
  // frame is top row first.
  CHECK(int(f.at(160, 0)[0]) + f.at(160, 0)[1] + f.at(160, 0)[2] < 30);
  CHECK(int(f.at(160, 239)[1]) > 60);

  // A larger frame after a smaller one (the offscreen buffer grows), and a
  // frame of another shape.
  Frame big, tall;
  REQUIRE(draw(env, 800, 600, big));
  CHECK(robot_pixels(big) > 4 * robot_pixels(f) / 2);
  REQUIRE(draw(env, 100, 300, tall));
  CHECK(robot_pixels(tall) > 100);
}

TEST_CASE("frames depend on the state only, and two instances render apart",
          "[envs][render]") {
  Env a(lib(), "hopper"), b(lib(), "hopper");
  REQUIRE(a.reset(5) == VMFER_OK);
  REQUIRE(b.reset(5) == VMFER_OK);
  Frame a0, b0;
  if (!draw(a, 200, 150, a0)) return;
  REQUIRE(draw(b, 200, 150, b0));
  CHECK(a0.rgb == b0.rgb);  // same state, same size: same frame

  // a moves on; b, rendered in between at another size, stays as it was.
  TestRng rng(9);
  vmfer_step_result_t r{};
  for (int i = 0; i < 8; ++i) REQUIRE(a.step(rng.action(a.spec()), r) == 0);
  Frame b_other, a1, b1, a1_again;
  REQUIRE(draw(b, 320, 240, b_other));
  REQUIRE(draw(a, 200, 150, a1));
  REQUIRE(draw(b, 200, 150, b1));
  REQUIRE(draw(a, 200, 150, a1_again));
  CHECK(a1.rgb != a0.rgb);
  CHECK(b1.rgb == b0.rgb);
  CHECK(a1_again.rgb == a1.rgb);
}

TEST_CASE("rendering changes nothing a task reports", "[envs][render]") {
  for (const char *id : {"hopper", "ant", "reach"}) {
    INFO(id);
    Env plain(lib(), id), drawn(lib(), id);
    REQUIRE(plain.reset(11) == VMFER_OK);
    REQUIRE(drawn.reset(11) == VMFER_OK);
    Frame f;
    if (!draw(drawn, 96, 72, f)) return;
    TestRng rng(4);
    for (int t = 0; t < 30; ++t) {
      const std::vector<float> action = rng.action(plain.spec());
      vmfer_step_result_t rp{}, rd{};
      REQUIRE(plain.step(action, rp) == VMFER_OK);
      REQUIRE(drawn.step(action, rd) == VMFER_OK);
      REQUIRE(draw(drawn, 96, 72, f));
      REQUIRE(plain.obs == drawn.obs);
      REQUIRE(rp.reward == rd.reward);
      REQUIRE(rp.terminated == rd.terminated);
      if (rp.terminated || rp.truncated) break;
    }
    Bytes sp, sd;
    REQUIRE(plain.save(sp) == VMFER_OK);
    REQUIRE(drawn.save(sd) == VMFER_OK);
    CHECK(sp.data == sd.data);
  }
}

TEST_CASE("reach draws its desired goal", "[envs][render]") {
  // Every reach episode starts from the same settled arm; only the goal
  // differs, so two seeds give two different frames only through the goal
  // marker.
  Env env(lib(), "reach");
  REQUIRE(env.reset(1) == VMFER_OK);
  Frame g1, g2, again;
  if (!draw(env, 160, 120, g1)) return;
  REQUIRE(env.reset(2) == VMFER_OK);
  REQUIRE(draw(env, 160, 120, g2));
  REQUIRE(env.reset(1) == VMFER_OK);
  REQUIRE(draw(env, 160, 120, again));
  CHECK(g1.rgb != g2.rgb);
  CHECK(again.rgb == g1.rgb);
}
