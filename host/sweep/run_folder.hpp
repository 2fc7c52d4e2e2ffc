// What a run's folder holds before the sweep starts, and what the sweep
// does with it: skip a finished run, resume one from its checkpoint, move
// anything else aside; a folder holding a run of another configuration
// stops the sweep before it starts.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>

#include <toml++/toml.h>

namespace vmfer::host::sweep {

/// status.toml of a run folder (written by the trainer).
struct Status {
  std::string state;  ///< running | interrupted | finished | failed
  int64_t step = 0, steps = 0;
  std::string message;
};
std::optional<Status> read_status(const std::string &run_dir);

/// What a run folder holds before the sweep starts.
enum class Prior {
  New,       ///< no folder, or an empty one
  Finished,  ///< done: skipped
  Resume,    ///< a checkpoint: `vmfer train --resume`
  Restart,   ///< no checkpoint: moved aside, started afresh
};
struct PriorState {
  Prior kind = Prior::New;
  int64_t step = 0;  ///< env steps already done (Resume)
  std::string note;  ///< e.g. the state found
};

/// Re-resolves a run folder's config.toml with today's plugins, so that a
/// value written in an older accepted form (say hidden = "256,256" for a
/// list parameter) compares equal to the same value in today's form.
/// Returns nullopt when the file no longer resolves.
using Normalizer =
    std::function<std::optional<toml::table>(const std::string &path)>;

/// Classifies run_dir for a run whose resolved configuration is `expected`.
/// When the folder's config.toml differs as written, it is compared again
/// after `normalize` (if given). Throws ConfigError when the folder holds a
/// run of another configuration or is not a folder.
PriorState classify(const std::string &run_dir, const toml::table &expected,
                    const Normalizer &normalize = {});

/// The first difference between two resolved configurations that matters
/// ("" when none): keys present on both sides, plugin_paths ignored, floats
/// compared to the precision config.toml is written with.
std::string config_difference(const toml::table &expected,
                              const toml::table &found);

/// Renames run_dir to run_dir.failed-<n> (first free n); returns the name.
std::string move_aside(const std::string &run_dir);

}  // namespace vmfer::host::sweep
