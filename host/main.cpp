// vmfer: the host program.
//
//   vmfer train [CONFIG.toml] [--set table.key=value ...] [--out DIR]
//   vmfer train --resume RUN_DIR
//   vmfer report RUN_DIR ... [--out DIR] [--last N] [--resamples N]
//   vmfer sweep SWEEP.toml [--jobs N] [--out DIR] [--dry-run]
//   vmfer render RUN_DIR [--episodes N] [--out FILE] [--width W] [--height H]
//                [--fps F]
//   vmfer plugins [--path P ...]
//   vmfer describe ID [--path P ...]
//   vmfer check LIBRARY|FOLDER ... [--timeout S]
//
// Exit codes: 0 success, 1 run-time failure, 2 usage or configuration error,
// 130 interrupted (SIGINT/SIGTERM; the run folder keeps what was written).
#include <CLI/CLI.hpp>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include "check/check.hpp"
#include "core/catalog.hpp"
#include "core/errors.hpp"
#include "core/guard.hpp"
#include "core/loader.hpp"
#include "core/text.hpp"
#include "render/render.hpp"
#include "report/report.hpp"
#include "sweep/sweep.hpp"
#include "train/trainer.hpp"

using namespace vmfer::host;

namespace {

/// The subcommands and what each one's options parse into.
struct Commands {
  CLI::App *train = nullptr, *plugins = nullptr, *describe = nullptr,
           *check = nullptr, *report = nullptr, *sweep = nullptr,
           *render = nullptr;
  std::string config_path, out, resume_dir;
  std::vector<std::string> sets, paths;  // paths: plugins and describe
  std::string describe_id;
  std::vector<std::string> check_libs;
  unsigned check_timeout = 120;
  bool check_json = false;
  ReportOptions report_opt;
  SweepOptions sweep_opt;
  RenderOptions render_opt;
};

void add_train(CLI::App &app, Commands &c) {
  c.train = app.add_subcommand(
      "train", "train an agent (built-in default without CONFIG)");
  c.train->add_option("config", c.config_path, "configuration file (TOML)");
  c.train->add_option("--set", c.sets,
                      "override: table.key=value (repeatable)");
  c.train->add_option("--out", c.out,
                      "run folder (must not exist or be empty)");
  c.train->add_option("--resume", c.resume_dir,
                      "continue the run in this folder from its checkpoint");
}

void add_plugins_and_describe(CLI::App &app, Commands &c) {
  c.plugins = app.add_subcommand("plugins", "list the plugins found");
  c.plugins->add_option("--path", c.paths,
                        "extra plugin folder or library (repeatable)");
  c.describe = app.add_subcommand(
      "describe",
      "show the parameters of a plugin, or of the host tables run and replay");
  c.describe->add_option("id", c.describe_id, "plugin id")->required();
  c.describe->add_option("--path", c.paths,
                         "extra plugin folder or library (repeatable)");
}

void add_check(CLI::App &app, Commands &c) {
  c.check = app.add_subcommand(
      "check", "run the ABI conformance checks on plugin libraries");
  c.check->add_option("library", c.check_libs, "plugin library (.so) or folder")
      ->required();
  c.check
      ->add_option("--timeout", c.check_timeout,
                   "seconds per library before it counts as hung")
      ->check(CLI::Range(1u, 86400u))
      ->capture_default_str();
  c.check->add_flag("--json", c.check_json,
                    "print one JSON document with every result, for tools");
}

void add_report(CLI::App &app, Commands &c) {
  c.report = app.add_subcommand("report",
                                "tables and learning curves from run folders");
  c.report
      ->add_option("runs", c.report_opt.inputs,
                   "run folders, or folders that hold run folders")
      ->required();
  c.report->add_option(
      "--out", c.report_opt.out,
      "folder for report.md, report.csv and the figures (default: report)");
  c.report
      ->add_option("--last", c.report_opt.last,
                   "evaluations averaged for a run's final performance")
      ->capture_default_str();
  c.report
      ->add_option("--resamples", c.report_opt.resamples,
                   "bootstrap resamples of every interval (100 to 1000000)")
      ->capture_default_str();
}

void add_sweep(CLI::App &app, Commands &c) {
  c.sweep = app.add_subcommand(
      "sweep", "run a grid of configurations (worker processes or MPI ranks)");
  c.sweep->add_option("file", c.sweep_opt.file, "sweep file (TOML)")
      ->required();
  // 0 would be taken for the default (SweepOptions): refused, not guessed.
  c.sweep
      ->add_option("--jobs", c.sweep_opt.jobs,
                   "runs at a time, at least 1 (default: the number of "
                   "cores; under mpirun/srun: 1 per rank)")
      ->check([](const std::string &s) -> std::string {
        return s.find_first_not_of('0') == std::string::npos
                   ? "give at least 1 run at a time, or leave --jobs out "
                     "for the default (the number of cores)"
                   : "";
      });
  c.sweep->add_option("--out", c.sweep_opt.out,
                      "sweep folder (default: the file's `out`)");
  c.sweep->add_flag("--dry-run", c.sweep_opt.dry_run,
                    "print the runs and exit");
}

void add_render(CLI::App &app, Commands &c) {
  RenderOptions &o = c.render_opt;
  c.render = app.add_subcommand("render",
                                "record a trained policy as an animated WebP");
  c.render->add_option("run", o.run_dir, "run folder")->required();
  c.render->add_option("--episodes", o.episodes, "episodes, 1 to 1000")
      ->capture_default_str();
  c.render->add_option("--out", o.out,
                       "output file (animated WebP; default "
                       "RUN_DIR/render.webp)");
  c.render->add_option("--width", o.width,
                       "frame width in pixels (default: the task's)");
  c.render->add_option("--height", o.height,
                       "frame height in pixels (default: the task's)");
  c.render
      ->add_option("--fps", o.fps,
                   "frames per second, 1 to 50 (played in real time)")
      ->capture_default_str();
}

/// Names an unknown subcommand, with the closest one; false when the first
/// argument is an option or a known command.
bool unknown_command(CLI::App &app, int argc, char **argv) {
  if (argc < 2 || argv[1][0] == '-') return false;
  std::vector<std::string> names;
  for (const CLI::App *sub : app.get_subcommands({}))
    names.push_back(sub->get_name());
  if (std::find(names.begin(), names.end(), argv[1]) != names.end())
    return false;
  std::fprintf(stderr, "vmfer: error: unknown command '%s'%s; commands: %s\n",
               argv[1], did_you_mean(argv[1], names).c_str(),
               join(names, ", ").c_str());
  return true;
}

/// Runs the command that was parsed; returns its exit code.
int run_command(Commands &c) {
  if (*c.train)
    return train_command(c.config_path.empty()
                             ? std::nullopt
                             : std::optional<std::string>(c.config_path),
                         c.sets, c.out, c.resume_dir);
  if (*c.plugins) return plugins_command(c.paths);
  if (*c.describe) return describe_command(c.describe_id, c.paths);
  if (*c.report) return report_command(c.report_opt);
  if (*c.sweep) {
    // The sweep ends with `vmfer report` of its finished runs.
    c.sweep_opt.report = [](const std::vector<std::string> &runs,
                            const std::string &report_out) {
      ReportOptions ro;
      ro.inputs = runs;
      ro.out = report_out;
      return report_command(ro);
    };
    return sweep_command(c.sweep_opt);
  }
  if (*c.render) return render_command(c.render_opt);
  if (*c.check)
    return check_command(c.check_libs, c.check_timeout, c.check_json);
  return 2;
}

}  // namespace

int main(int argc, char **argv) {
  // The loader's probe process (loader.hpp): not a user command.
  if (argc >= 3 && std::string(argv[1]) == "__probe-library")
    return PluginSet::probe_main(
        std::vector<std::string>(argv + 2, argv + argc));
  install_fatal_signal_handlers();
  CLI::App app{
      "vmfer: reinforcement-learning trainer with plugin algorithms, "
      "environments and replay samplers (vMFER)"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("vmfer ") + VMFER_VERSION);

  // In this order in --help.
  Commands commands;
  add_train(app, commands);
  add_plugins_and_describe(app, commands);
  add_check(app, commands);
  add_report(app, commands);
  add_sweep(app, commands);
  add_render(app, commands);

  if (unknown_command(app, argc, argv)) return 2;
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError &e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }

  try {
    return run_command(commands);
  } catch (const ConfigError &e) {
    std::fprintf(stderr, "vmfer: error: %s\n", e.what());
    return 2;
  } catch (const RunError &e) {
    std::fprintf(stderr, "vmfer: error: %s\n", e.what());
    return 1;
  } catch (const std::exception &e) {
    std::fprintf(stderr, "vmfer: error: %s\n", e.what());
    return 1;
  }
}
