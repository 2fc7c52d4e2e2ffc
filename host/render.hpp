// `vmfer render`: records a trained policy on a MuJoCo task.
#pragma once

#include <string>

namespace vmfer::host {

struct RenderOptions {
  std::string run_dir;
  unsigned episodes = 1;
  std::string out;  ///< default: RUN_DIR/render.<ext>
};

/// Renders the run's deterministic policy. Returns the exit code.
int render_command(const RenderOptions &options);

}  // namespace vmfer::host
