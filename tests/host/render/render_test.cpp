// `vmfer render` as users meet it: a trained run recorded as an animated
// WebP that libwebp's own decoder reads back, and a clear error for every
// run it cannot record.
//
// Recording needs OSMesa (libOSMesa.so.8, Debian's libosmesa6, installed by
// scripts/install-deps.sh). On a machine without it the recording test is
// skipped (ctest reports it so) and another checks instead that render exits
// 1 naming OSMesa and the package; on a machine with it, that one is
// skipped.
#include <catch2/catch.hpp>

#include <dlfcn.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "../../support/csv.hpp"
#include "../../support/process.hpp"
#include "../../support/skip.hpp"
#include "../../support/webp.hpp"
#include "render/render.hpp"

using vmfer::test::Result;
using vmfer::test::run;
using vmfer::test::sh;
using vmfer::test::TempDir;
namespace fs = std::filesystem;

namespace {

const std::string kExe = VMFER_EXE;

Result cli(const std::string &args) {
  return run("env -u VMFER_PLUGIN_PATH " + sh(kExe) + " " + args);
}

/// A short TD3 run of env (few steps: the policy is barely trained, which
/// is all rendering needs), with one evaluation episode at the end.
std::string train(const TempDir &tmp, const std::string &env,
                  const std::string &name = "run") {
  const std::string dir = tmp / name;
  const Result r = cli("train --set env.plugin=" + env +
                       " --set actor_sampler.plugin=same --set run.steps=300"
                       " --set run.warmup_steps=100 --set run.batch_size=32"
                       " --set run.eval_every=300 --set run.eval_episodes=1"
                       " --set run.progress=off --out " +
                       sh(dir));
  INFO(r.err);
  REQUIRE(r.code == 0);
  return dir;
}

bool machine_has_osmesa() {
  return dlopen("libOSMesa.so.8", RTLD_NOW | RTLD_LOCAL) != nullptr;
}

struct Episode {
  double ret = 0;
  uint64_t steps = 0, frames = 0;
};

/// The "episode i/n: return R, S steps, F frames" lines of render's output.
std::vector<Episode> episodes(const std::string &out) {
  std::vector<Episode> v;
  std::istringstream lines(out);
  for (std::string line; std::getline(lines, line);) {
    unsigned i = 0, n = 0;
    unsigned long long steps = 0, frames = 0;
    double ret = 0;
    if (std::sscanf(line.c_str(), "episode %u/%u: return %lf, %llu steps", &i,
                    &n, &ret, &steps) != 4)
      continue;
    const auto comma = line.rfind(", ");
    if (comma == std::string::npos ||
        std::sscanf(line.c_str() + comma, ", %llu frames", &frames) != 1)
      continue;
    v.push_back({ret, steps, frames});
  }
  return v;
}

}  // namespace

TEST_CASE("without OSMesa vmfer render says which package to install",
          "[cli][render]") {
  if (machine_has_osmesa())
    VMFER_SKIP(
        "this machine has OSMesa: the refusal without it cannot "
        "happen here");
  TempDir tmp;
  const std::string dir = train(tmp, "hopper");
  const std::string out = tmp / "hop.webp";
  const Result r =
      cli("render " + sh(dir) +
          " --episodes 2 --width 160 --height 120 --out " + sh(out));
  CHECK(r.code == 1);
  CHECK_THAT(r.err, Catch::Contains("cannot render on this machine") &&
                        Catch::Contains("apt-get install libosmesa6"));
  CHECK_FALSE(fs::exists(out));
}

TEST_CASE("vmfer render records a hopper run as an animated WebP",
          "[cli][render]") {
  if (!machine_has_osmesa())
    VMFER_SKIP(
        "this machine has no OSMesa (libOSMesa.so.8: apt-get install "
        "libosmesa6), which recording needs");
  TempDir tmp;
  const std::string dir = train(tmp, "hopper");
  const std::string out = tmp / "hop.webp";
  const Result r =
      cli("render " + sh(dir) +
          " --episodes 2 --width 160 --height 120 --out " + sh(out));
  INFO(r.out << r.err);
  REQUIRE(r.code == 0);
  CHECK_THAT(r.err, Catch::Contains("one frame every 4 steps"));

  // Episode e is evaluation episode e with the restored policy: the first
  // one's return is the run's last evaluation return.
  const std::vector<Episode> eps = episodes(r.out);
  REQUIRE(eps.size() == 2);
  const auto eval = vmfer::test::read_csv(dir + "/eval.csv");
  REQUIRE(!eval.rows.empty());
  CHECK(eps[0].ret == Approx(eval.column("return_mean").back()).margin(0.006));

  // Frames: the reset state, every 4th state, and the last one.
  uint64_t frames = 0;
  double seconds = 0;
  for (const Episode &e : eps) {
    CHECK(e.frames == 1 + (e.steps + 3) / 4);
    frames += e.frames;
    seconds += double(e.steps) * 0.008 + 0.5;
  }
  CHECK_THAT(r.out,
             Catch::Contains("wrote " + out + ": " + std::to_string(frames) +
                             " frames of 160x120"));

  const vmfer::test::Animation a = vmfer::test::decode_webp(out);
  CHECK(a.width == 160u);
  CHECK(a.height == 120u);
  CHECK(a.loop_count == 0u);  // loops forever
  REQUIRE(a.frames.size() == frames);
  CHECK(a.end_ms.back() == std::lround(1000 * seconds));
  // Each episode's last frame is held for half a second.
  const std::size_t last = eps[0].frames - 1;
  CHECK(a.end_ms[last] - a.end_ms[last - 1] >= 500);
  std::set<uint32_t> colours;
  const auto &f0 = a.frames[0];
  for (std::size_t i = 0; i + 2 < f0.size(); i += 3)
    colours.insert(uint32_t(f0[i]) << 16 | uint32_t(f0[i + 1]) << 8 |
                   f0[i + 2]);
  CHECK(colours.size() > 100);
  CHECK(a.frames[0] != a.frames[1]);  // the hopper moves

  // Without --out the animation goes into the run folder.
  const Result d = cli("render " + sh(dir) + " --width 64 --height 64");
  INFO(d.err);
  REQUIRE(d.code == 0);
  const vmfer::test::Animation da =
      vmfer::test::decode_webp(dir + "/render.webp");
  CHECK(da.width == 64u);
  CHECK(da.frames.size() == eps[0].frames);
}

TEST_CASE("vmfer render refuses a run it cannot record", "[cli][render]") {
  TempDir tmp;
  SECTION("not a run folder") {
    const Result r = cli("render " + sh(tmp / "nothing"));
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Catch::Contains("no such run folder"));
    const Result e = cli("render " + sh(tmp.path.string()));
    CHECK(e.code == 2);
    CHECK_THAT(e.err, Catch::Contains("config.toml: not found"));
  }
  SECTION("a run without a checkpoint") {
    const std::string dir = train(tmp, "hopper");
    fs::remove(dir + "/checkpoint.vmfer");
    const Result r = cli("render " + sh(dir));
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Catch::Contains("checkpoint.vmfer: no checkpoint"));
    CHECK_FALSE(fs::exists(dir + "/render.webp"));
  }
  SECTION("a task without the render extension") {
    const std::string dir = train(tmp, "pendulum");
    const Result r = cli("render " + sh(dir));
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Catch::Contains("env 'pendulum' cannot be rendered") &&
                          Catch::Contains("vmfer.env.render/1"));
    CHECK_FALSE(fs::exists(dir + "/render.webp"));
  }
  SECTION("bad options") {
    const std::string dir = train(tmp, "hopper");
    const Result mp4 =
        cli("render " + sh(dir) + " --out " + sh(tmp / "video.mp4"));
    CHECK(mp4.code == 2);
    CHECK_THAT(mp4.err,
               Catch::Contains("animated WebP") && Catch::Contains("*.webp"));
    const Result big = cli("render " + sh(dir) + " --width 4096");
    CHECK(big.code == 2);
    CHECK_THAT(big.err, Catch::Contains("draws at most 2048x2048"));
    const Result fps = cli("render " + sh(dir) + " --fps 120");
    CHECK(fps.code == 2);
    CHECK_THAT(fps.err, Catch::Contains("1 to 50"));
    const Result none = cli("render " + sh(dir) + " --episodes 0");
    CHECK(none.code == 2);
    CHECK_THAT(none.err, Catch::Contains("at least 1"));
    // Unbounded, it would run for ever: the time limit ends it.
    const Result many = run("timeout 60 env -u VMFER_PLUGIN_PATH " + sh(kExe) +
                            " render " + sh(dir) + " --episodes 4000000000");
    CHECK(many.code == 2);
    CHECK_THAT(many.err, Catch::Contains("--episodes 4000000000: give at "
                                         "most 1000 episodes"));
    // A missing output folder is found before any episode runs.
    const std::string lost = tmp / "missing/hop.webp";
    const Result nowhere = cli("render " + sh(dir) + " --out " + sh(lost));
    CHECK(nowhere.code == 2);
    CHECK_THAT(nowhere.err,
               Catch::Contains("cannot write into " + (tmp / "missing") +
                               ": No such file or directory"));
    CHECK_THAT(nowhere.out, !Catch::Contains("episode 1/1"));
  }
  SECTION("a corrupted checkpoint cannot be rendered") {
    const std::string dir = train(tmp, "hopper");
    const std::string ck = dir + "/checkpoint.vmfer";
    std::string bytes = vmfer::test::slurp(ck);
    bytes[bytes.size() / 2] ^= 0x40;
    std::ofstream(ck, std::ios::binary | std::ios::trunc) << bytes;
    const Result r = cli("render " + sh(dir));
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Catch::Contains("corrupted (checksum mismatch); it "
                                      "cannot be rendered"));
    CHECK_FALSE(fs::exists(dir + "/render.webp"));
  }
}

TEST_CASE("frames are spaced to play in real time at about --fps", "[render]") {
  using vmfer::host::render_stride;
  // The MuJoCo tasks' step times at the default 30 frames/s.
  CHECK(render_stride(0.008, 30) == 4u);   // hopper, walker2d: 32 ms
  CHECK(render_stride(0.015, 30) == 2u);   // humanoid: 30 ms
  CHECK(render_stride(0.04, 30) == 1u);    // swimmer, reach: 40 ms
  CHECK(render_stride(0.05, 30) == 1u);    // halfcheetah, ant: 50 ms
  CHECK(render_stride(0.008, 50) == 3u);   // 24 ms, not 16
  CHECK(render_stride(0.001, 50) == 20u);  // never under 20 ms a frame
  CHECK(render_stride(0.0001, 50) == 200u);
  CHECK(render_stride(2.0, 1) == 1u);
  CHECK(render_stride(1e-12, 1) == 1000000u);  // bounded
}
