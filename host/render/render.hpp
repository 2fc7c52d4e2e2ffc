// host/render: the `vmfer render` command.
//
// Owns recording a trained policy: the episodes it runs (render.cpp) and
// the animated WebP they become (animation.hpp).
//
// May include: core/ and itself ("render/..."); never another command.
//
// `vmfer render`: records a trained policy as an animated WebP.
//
// Reads RUN_DIR/config.toml, creates the run's environment and algorithm,
// restores the algorithm from RUN_DIR/checkpoint.vmfer, and runs `episodes`
// episodes of the deterministic policy, seeded as the run's evaluation
// episodes (episode e is evaluation episode e). Frames come from the
// environment's render extension (vmfer.env.render/1): every k-th state,
// k chosen so that the animation plays in real time at about `fps` frames
// per second, plus each episode's last state, held for half a second.
#pragma once

#include <cstdint>
#include <string>

namespace vmfer::host {

struct RenderOptions {
  std::string run_dir;
  unsigned episodes = 1;
  std::string out;      ///< default: RUN_DIR/render.webp
  unsigned width = 0;   ///< 0: the environment's default
  unsigned height = 0;  ///< 0: the environment's default
  double fps = 30;      ///< target frames per second of the animation
};

/// The file extension of what render writes.
inline constexpr const char *kRenderExtension = ".webp";

/// How many states apart two frames are: about 1 / (fps * step_seconds),
/// at least 1, and enough that a frame lasts at least 20 ms (browsers
/// slow down animations with shorter frames).
uint32_t render_stride(double step_seconds, double fps);

/// Renders the run's deterministic policy. Returns the exit code; throws
/// ConfigError (no run, no checkpoint, a task without the render extension)
/// or RunError (the machine cannot render, a plugin call failed, the file
/// cannot be written).
int render_command(const RenderOptions &options);

}  // namespace vmfer::host
