// vmfer: the host program.
//
//   vmfer train [CONFIG.toml] [--set table.key=value ...] [--out DIR]
//   vmfer train --resume RUN_DIR
//   vmfer report RUN_DIR ... [--out DIR] [--last N]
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

  std::string config_path, out;
  std::vector<std::string> sets, paths;
  std::string describe_id;

  auto *train_cmd = app.add_subcommand(
      "train", "train an agent (built-in default without CONFIG)");
  train_cmd->add_option("config", config_path, "configuration file (TOML)");
  train_cmd->add_option("--set", sets,
                        "override: table.key=value (repeatable)");
  train_cmd->add_option("--out", out,
                        "run folder (must not exist or be empty)");
  std::string resume_dir;
  train_cmd->add_option("--resume", resume_dir,
                        "continue the run in this folder from its checkpoint");

  auto *plugins_cmd = app.add_subcommand("plugins", "list the plugins found");
  plugins_cmd->add_option("--path", paths,
                          "extra plugin folder or library (repeatable)");

  auto *describe_cmd = app.add_subcommand(
      "describe",
      "show the parameters of a plugin, or of the host tables run and replay");
  describe_cmd->add_option("id", describe_id, "plugin id")->required();
  describe_cmd->add_option("--path", paths,
                           "extra plugin folder or library (repeatable)");

  std::vector<std::string> check_libs;
  unsigned check_timeout = 120;
  auto *check_cmd = app.add_subcommand(
      "check", "run the ABI conformance checks on plugin libraries");
  check_cmd->add_option("library", check_libs, "plugin library (.so) or folder")
      ->required();
  check_cmd
      ->add_option("--timeout", check_timeout,
                   "seconds per library before it counts as hung")
      ->check(CLI::Range(1u, 86400u))
      ->capture_default_str();
  bool check_json = false;
  check_cmd->add_flag("--json", check_json,
                      "print one JSON document with every result, for tools");

  ReportOptions report_opt;
  auto *report_cmd = app.add_subcommand(
      "report", "tables and learning curves from run folders");
  report_cmd
      ->add_option("runs", report_opt.inputs,
                   "run folders, or folders that hold run folders")
      ->required();
  report_cmd->add_option(
      "--out", report_opt.out,
      "folder for report.md, report.csv and the figures (default: report)");
  report_cmd
      ->add_option("--last", report_opt.last,
                   "evaluations averaged for a run's final performance")
      ->capture_default_str();

  SweepOptions sweep_opt;
  auto *sweep_cmd = app.add_subcommand(
      "sweep", "run a grid of configurations (worker processes or MPI ranks)");
  sweep_cmd->add_option("file", sweep_opt.file, "sweep file (TOML)")
      ->required();
  sweep_cmd->add_option("--jobs", sweep_opt.jobs,
                        "runs at a time (default: the number of cores; "
                        "under mpirun/srun: 1 per rank)");
  sweep_cmd->add_option("--out", sweep_opt.out,
                        "sweep folder (default: the file's `out`)");
  sweep_cmd->add_flag("--dry-run", sweep_opt.dry_run,
                      "print the runs and exit");

  RenderOptions render_opt;
  auto *render_cmd = app.add_subcommand(
      "render", "record a trained policy as an animated WebP");
  render_cmd->add_option("run", render_opt.run_dir, "run folder")->required();
  render_cmd->add_option("--episodes", render_opt.episodes, "episodes")
      ->capture_default_str();
  render_cmd->add_option("--out", render_opt.out,
                         "output file (animated WebP; default "
                         "RUN_DIR/render.webp)");
  render_cmd->add_option("--width", render_opt.width,
                         "frame width in pixels (default: the task's)");
  render_cmd->add_option("--height", render_opt.height,
                         "frame height in pixels (default: the task's)");
  render_cmd
      ->add_option("--fps", render_opt.fps,
                   "frames per second, 1 to 50 (played in real time)")
      ->capture_default_str();

  // An unknown subcommand is named, with the closest one.
  if (argc >= 2 && argv[1][0] != '-') {
    std::vector<std::string> names;
    for (const CLI::App *sub : app.get_subcommands({}))
      names.push_back(sub->get_name());
    if (std::find(names.begin(), names.end(), argv[1]) == names.end()) {
      std::fprintf(stderr,
                   "vmfer: error: unknown command '%s'%s; commands: %s\n",
                   argv[1], did_you_mean(argv[1], names).c_str(),
                   join(names, ", ").c_str());
      return 2;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError &e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }

  try {
    if (*train_cmd)
      return train_command(config_path.empty()
                               ? std::nullopt
                               : std::optional<std::string>(config_path),
                           sets, out, resume_dir);
    if (*plugins_cmd) return plugins_command(paths);
    if (*describe_cmd) return describe_command(describe_id, paths);
    if (*report_cmd) return report_command(report_opt);
    if (*sweep_cmd) {
      // The sweep ends with `vmfer report` of its finished runs.
      sweep_opt.report = [](const std::vector<std::string> &runs,
                            const std::string &report_out) {
        ReportOptions ro;
        ro.inputs = runs;
        ro.out = report_out;
        return report_command(ro);
      };
      return sweep_command(sweep_opt);
    }
    if (*render_cmd) return render_command(render_opt);
    if (*check_cmd) return check_command(check_libs, check_timeout, check_json);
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
  return 2;
}
