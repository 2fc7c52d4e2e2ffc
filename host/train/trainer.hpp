// host/train: the `vmfer train` command.
//
// Owns a training run from its configuration to its finished folder: the
// set-up (run.cpp) and the stages (stages.hpp: collect, learn, evaluate,
// record), the replay ring and hindsight relabelling (replay, her), what a
// checkpoint holds and how a run resumes from it bit-identically
// (trainer.cpp; the file format is the core's), and the command itself
// (command.cpp; this header is its entry point).
//
// May include: core/ and itself ("train/..."); never another command.
//
// `vmfer train`: a new run, or the continuation of one from its checkpoint.
//
// Per environment step the trainer runs the stages of stages.hpp: collect
// (act, step, store), learn (the configured number of gradient steps once
// warm-up is over), then evaluate, record and checkpoint when they are due.
// Interrupted (SIGINT / SIGTERM) between two steps, it writes a checkpoint
// and exits with 130; a second signal ends the process at once.
#pragma once

#include <csignal>
#include <optional>
#include <string>
#include <vector>

#include "core/config.hpp"
#include "core/loader.hpp"

namespace vmfer::host {

/// The SIGINT and SIGTERM handlers of one `vmfer train`, installed for the
/// life of the scope and then restored. `vmfer train` holds one from before
/// the plugins are loaded until after they are unloaded, so that no signal
/// in that time ends the process by the default action (exit 143 while the
/// host tears down a finished run). A signal before the run begins (while
/// the plugins are loaded and their instances made, before the run folder
/// exists) ends the process at once with 130: there is nothing to keep. Once
/// the run has begun, a first signal makes the training stop after its
/// current step, with a checkpoint; one that comes after the last step
/// changes nothing (the run is complete and exits 0); a second ends the
/// process at once with 130. train() and resume() install their own scope
/// when none is held. Not reentrant: one scope at a time, on the main
/// thread.
class InterruptScope {
 public:
  InterruptScope();
  ~InterruptScope();
  InterruptScope(const InterruptScope &) = delete;
  InterruptScope &operator=(const InterruptScope &) = delete;

  /// Whether a scope is held now.
  static bool held();

 private:
  struct sigaction old_int_ {
  }, old_term_{};
};

/// The run folder: out_override, else run.out, else
/// runs/<YYYYmmdd-HHMMSS>-<env>-<algorithm>-s<seed>.
std::string run_folder(const Config &config, const std::string &out_override);

/// Runs a new training into run_dir (which must not exist or be empty).
/// Every plugin instance is created and checked before the folder is made.
/// Returns the exit code (0, or 130 when interrupted). Throws ConfigError /
/// RunError.
/// `refusals` (the loader's, already shown on stderr) go into log.txt.
int train(const Config &config, const std::string &run_dir,
          const std::vector<std::string> &refusals = {});

/// Checks, before the configuration is resolved, that the checkpoint of
/// run_dir is intact and that every plugin it was written with is found
/// with the same version. Throws ConfigError saying what is wrong.
void check_resumable(const std::string &run_dir, const PluginSet &plugins);

/// Continues the run in run_dir from its checkpoint. config is the run's
/// configuration (its config.toml, with any --set overrides) and must equal
/// the one the checkpoint was written with, except for run.out and
/// run.progress; otherwise ConfigError lists the keys that differ. With
/// `plugins`, the checkpoint's configuration is resolved again by today's
/// plugins before it is compared, so that a value written in an older
/// accepted form (hidden = "256,256" for a list parameter) still matches.
int resume(const Config &config, const std::string &run_dir,
           const std::vector<std::string> &refusals = {},
           const PluginSet *plugins = nullptr);

/// `vmfer train [CONFIG] [--set ...] [--out DIR]` and `vmfer train --resume
/// RUN_DIR`: loads the plugins the configuration names, then train() or
/// check_resumable() and resume(), all inside one InterruptScope. Returns the
/// exit code; throws ConfigError / RunError.
int train_command(const std::optional<std::string> &config_path,
                  const std::vector<std::string> &sets, const std::string &out,
                  const std::string &resume_dir);

}  // namespace vmfer::host
