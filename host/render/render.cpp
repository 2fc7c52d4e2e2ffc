#include "render/render.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <vector>

#include "core/checkpoint.hpp"
#include "core/config.hpp"
#include "core/errors.hpp"
#include "core/instances.hpp"
#include "core/loader.hpp"
#include "core/run_files.hpp"
#include "core/seeds.hpp"
#include "render/animation.hpp"

namespace fs = std::filesystem;

namespace vmfer::host {

namespace {

/// Each episode's last frame stays this long before the next episode.
constexpr double kHoldSeconds = 0.5;
/// Browsers show frames of 10 ms or less for 100 ms; stay above that.
constexpr double kMinFrameSeconds = 0.02;
/// Most episodes one animation holds (--episodes).
constexpr unsigned kMaxEpisodes = 1000;

std::string bounded(const char *s) {
  return s ? std::string(s, strnlen(s, 4 * VMFER_ERROR_BUFFER_SIZE)) : "";
}

std::string fmt(const char *f, double x) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, x);
  return buf;
}

/// The environment's render extension, checked; throws ConfigError when the
/// environment has none.
const vmfer_env_render_t &render_extension(const EnvHandle &env) {
  const vmfer_env_t *e = env.raw();
  const auto *ext = static_cast<const vmfer_env_render_t *>(
      e->get_extension(e, VMFER_EXT_ENV_RENDER));
  if (!ext)
    throw ConfigError(env.who().name() +
                      " cannot be rendered: it does not offer the extension " +
                      VMFER_EXT_ENV_RENDER +
                      " (the MuJoCo tasks do, e.g. hopper)");
  if (!ext->info || !ext->render)
    throw RunError(env.who().name() + ": its " + VMFER_EXT_ENV_RENDER +
                   " table has a NULL member");
  const vmfer_env_render_info_t *info = ext->info(e);
  if (!info || !(info->step_seconds > 0) ||
      !std::isfinite(info->step_seconds) || info->default_width < 1 ||
      info->default_height < 1 || info->default_width > info->max_width ||
      info->default_height > info->max_height)
    throw RunError(env.who().name() +
                   ": its render info is invalid (step_seconds must be "
                   "finite and > 0, the default size between 1 and the "
                   "maximum)");
  return *ext;
}

/// Throws ConfigError, with the system's reason, unless the folder that
/// is to hold `out` exists and can be written: checked before any episode
/// runs, not after all of them.
void check_output_folder(const std::string &out) {
  const fs::path parent = fs::path(out).parent_path();
  const std::string folder = parent.empty() ? "." : parent.string();
  struct stat st {};
  if (::stat(folder.c_str(), &st) != 0)
    throw ConfigError("--out " + out + ": cannot write into " + folder + ": " +
                      std::strerror(errno));
  if (!S_ISDIR(st.st_mode))
    throw ConfigError("--out " + out + ": cannot write into " + folder +
                      ": it is not a folder");
  if (::access(folder.c_str(), W_OK) != 0)
    throw ConfigError("--out " + out + ": cannot write into " + folder + ": " +
                      std::strerror(errno));
}

/// The file `vmfer render` writes, once the options are checked. Throws
/// ConfigError.
std::string checked_output(const RenderOptions &opt) {
  const fs::path dir(opt.run_dir);
  std::error_code ec;
  if (!fs::is_directory(dir, ec))
    throw ConfigError(opt.run_dir + ": no such run folder");
  const fs::path config_file = dir / "config.toml";
  if (!fs::is_regular_file(config_file, ec))
    throw ConfigError(config_file.string() +
                      ": not found; RUN_DIR is a folder written by `vmfer "
                      "train`");
  if (opt.episodes < 1) throw ConfigError("--episodes must be at least 1");
  if (opt.episodes > kMaxEpisodes)
    throw ConfigError("--episodes " + std::to_string(opt.episodes) +
                      ": give at most " + std::to_string(kMaxEpisodes) +
                      " episodes (the whole animation is held in memory "
                      "until it is written)");
  if (!(opt.fps >= 1 && opt.fps <= 50))
    throw ConfigError("--fps " + fmt("%g", opt.fps) +
                      ": give 1 to 50 frames per second");
  const std::string out =
      opt.out.empty()
          ? (dir / (std::string("render") + kRenderExtension)).string()
          : opt.out;
  if (fs::path(out).extension() != kRenderExtension)
    throw ConfigError("--out " + out +
                      ": vmfer render writes an animated WebP; name the "
                      "file *" +
                      kRenderExtension);
  check_output_folder(out);
  return out;
}

/// The episodes of one render: the policy acting in the environment, and
/// the animation of what the environment draws.
class Episodes {
 public:
  Episodes(EnvHandle &env, AlgorithmHandle &alg, const vmfer_env_render_t &ext,
           uint32_t width, uint32_t height, uint32_t stride, double dt)
      : env_(env),
        alg_(alg),
        ext_(ext),
        width_(width),
        height_(height),
        stride_(stride),
        dt_(dt),
        obs_dim_(env.spec().obs_dim),
        goal_dim_(env.spec().goal_dim),
        writer_(width, height),
        frame_(std::size_t(width) * height * 3),
        obs_(obs_dim_),
        alg_obs_(obs_dim_ + goal_dim_),
        action_(env.spec().action_dim),
        achieved_(goal_dim_),
        desired_(goal_dim_) {}

  /// Runs episode e (of `of`), seeded as evaluation episode e, its first
  /// frame at `clock` seconds, and prints a line about it. Returns its
  /// length in steps.
  uint64_t run(unsigned e, unsigned of, uint64_t seed, double clock) {
    env_.reset(derive(seed, kEvalEpisode, e), obs_.data());
    observe();
    const uint64_t frames_before = writer_.frames();
    draw(clock);
    double ret = 0;
    uint64_t len = 0;
    for (;;) {
      alg_.act(1, alg_obs_.data(), true, action_.data());
      const vmfer_step_result_t r = env_.step(action_.data(), obs_.data());
      observe();
      ret += r.reward;
      ++len;
      const bool end = r.terminated || r.truncated ||
                       len >= 100 * uint64_t(env_.spec().max_episode_steps);
      if (len % stride_ == 0 || end) draw(clock + double(len) * dt_);
      if (end) break;
    }
    std::string success;
    if (goal_dim_) {
      float s = 0;
      env_.is_success(1, achieved_.data(), desired_.data(), &s);
      success = s > 0.5f ? ", success" : ", no success";
    }
    std::printf("episode %u/%u: return %.2f, %llu steps%s, %llu frames\n",
                e + 1, of, ret, (unsigned long long)len, success.c_str(),
                (unsigned long long)(writer_.frames() - frames_before));
    std::fflush(stdout);
    return len;
  }

  AnimationWriter &writer() { return writer_; }

 private:
  /// Draws the current state as the frame starting at t seconds (unless a
  /// frame already starts in that millisecond).
  void draw(double t) {
    const int64_t ms = std::llround(1000.0 * t);
    if (ms <= last_ms_) return;
    const int32_t st = ext_.render(env_.raw(), width_, height_, frame_.data());
    if (st == VMFER_ERROR_UNSUPPORTED)
      throw RunError(env_.who().name() + " cannot render on this machine: " +
                     bounded(env_.raw()->last_error(env_.raw())));
    if (st != VMFER_OK)
      throw RunError(env_.who().name() + ": render failed (" + status_name(st) +
                     "): " + bounded(env_.raw()->last_error(env_.raw())));
    writer_.add(frame_.data(), ms);
    last_ms_ = ms;
  }

  /// The algorithm sees the observation with the desired goal appended.
  void observe() {
    std::copy(obs_.begin(), obs_.end(), alg_obs_.begin());
    if (!goal_dim_) return;
    env_.goals(achieved_.data(), desired_.data());
    std::copy(desired_.begin(), desired_.end(), alg_obs_.begin() + obs_dim_);
  }

  EnvHandle &env_;
  AlgorithmHandle &alg_;
  const vmfer_env_render_t &ext_;
  const uint32_t width_, height_, stride_;
  const double dt_;
  const uint32_t obs_dim_, goal_dim_;
  AnimationWriter writer_;
  std::vector<uint8_t> frame_;
  int64_t last_ms_ = -1;
  std::vector<float> obs_, alg_obs_, action_, achieved_, desired_;
};

}  // namespace

uint32_t render_stride(double step_seconds, double fps) {
  constexpr double kMaxStride = 1e6;
  const double wanted = std::round(1.0 / (fps * step_seconds));
  const double shortest = std::ceil(kMinFrameSeconds / step_seconds - 1e-9);
  const double k = std::clamp(std::max(wanted, shortest), 1.0, kMaxStride);
  return uint32_t(k);
}

int render_command(const RenderOptions &opt) {
  const std::string out = checked_output(opt);
  // No run writes the folder meanwhile (a read-only one is only read).
  const RunLock lock(opt.run_dir, true);
  const Document doc =
      load_document((fs::path(opt.run_dir) / "config.toml").string(), {});
  PluginSet plugins;
  plugins.discover(plugin_paths(doc));
  for (const auto &r : plugins.refusals())
    std::fprintf(stderr, "vmfer: refused %s\n", r.c_str());
  const Config config = resolve(doc, plugins);

  Metrics metrics;
  Log log;
  Services env_svc("env", metrics, log), alg_svc("algorithm", metrics, log);
  EnvHandle env(*config.env.plugin, config.env.params, env_svc);
  const vmfer_env_render_t &ext = render_extension(env);
  const vmfer_env_render_info_t &info = *ext.info(env.raw());
  const uint32_t width = opt.width ? opt.width : info.default_width;
  const uint32_t height = opt.height ? opt.height : info.default_height;
  if (width > info.max_width || height > info.max_height)
    throw ConfigError("--width " + std::to_string(width) + " --height " +
                      std::to_string(height) + ": " + env.who().name() +
                      " draws at most " + std::to_string(info.max_width) + "x" +
                      std::to_string(info.max_height));

  AlgorithmHandle alg(*config.algorithm.plugin, config.algorithm.params,
                      algorithm_setup(config, env.spec()), alg_svc);
  restore_algorithm(opt.run_dir, alg);

  const double dt = info.step_seconds;
  const uint32_t stride = render_stride(dt, opt.fps);
  const uint64_t seed = uint64_t(config.run.integer("seed"));
  std::fprintf(stderr,
               "vmfer: rendering %u episode%s of %s with %s at %ux%u, one "
               "frame every %u step%s (%.1f frames/s)\n",
               opt.episodes, opt.episodes == 1 ? "" : "s",
               config.env.plugin_id.c_str(), config.algorithm.plugin_id.c_str(),
               width, height, stride, stride == 1 ? "" : "s",
               1.0 / (stride * dt));

  Episodes episodes(env, alg, ext, width, height, stride, dt);
  double clock = 0;  // animation time of the episode's first frame, seconds
  for (unsigned e = 0; e < opt.episodes; ++e) {
    const uint64_t len = episodes.run(e, opt.episodes, seed, clock);
    clock += double(len) * dt + kHoldSeconds;
  }
  AnimationWriter &writer = episodes.writer();
  const uint64_t bytes = writer.finish(std::llround(1000.0 * clock), out);
  std::printf(
      "wrote %s: %llu frames of %ux%u, %.1f s, %.1f KiB (animated WebP)\n",
      out.c_str(), (unsigned long long)writer.frames(), width, height, clock,
      double(bytes) / 1024.0);
  return 0;
}

}  // namespace vmfer::host
