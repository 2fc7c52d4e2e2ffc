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

#include "check.hpp"
#include "config.hpp"
#include "errors.hpp"
#include "guard.hpp"
#include "loader.hpp"
#include "params.hpp"
#include "render.hpp"
#include "report.hpp"
#include "sweep.hpp"
#include "text.hpp"
#include "trainer.hpp"

using namespace vmfer::host;

namespace {

void print_refusals(const PluginSet &plugins) {
  for (const auto &r : plugins.refusals())
    std::fprintf(stderr, "vmfer: refused %s\n", r.c_str());
}

int cmd_train(const std::optional<std::string> &config_path,
              const std::vector<std::string> &sets, const std::string &out,
              const std::string &resume_dir) {
  // Before the plugins are loaded, until after they are unloaded.
  const InterruptScope signals;
  if (!resume_dir.empty()) {
    if (!out.empty())
      throw ConfigError(
          "--out and --resume: a resumed run stays in its folder");
    // The run's own config.toml, unless another file is given (it must
    // resolve to the same configuration).
    const std::string path =
        config_path
            ? *config_path
            : (std::filesystem::path(resume_dir) / "config.toml").string();
    const Document doc = load_document(path, sets);
    PluginSet plugins;
    plugins.discover(plugin_paths(doc));
    print_refusals(plugins);
    check_resumable(resume_dir, plugins);
    return resume(resolve(doc, plugins), resume_dir, plugins.refusals(),
                  &plugins);
  }
  const Document doc = load_document(config_path, sets);
  PluginSet plugins;
  plugins.discover(plugin_paths(doc));
  print_refusals(plugins);
  const Config config = resolve(doc, plugins);
  return train(config, run_folder(config, out), plugins.refusals());
}

/// Folders stand for the *.so files in them (sorted).
std::vector<std::string> expand_libraries(const std::vector<std::string> &in) {
  std::vector<std::string> out;
  for (const auto &p : in) {
    std::error_code ec;
    if (!std::filesystem::is_directory(p, ec)) {
      out.push_back(p);
      continue;
    }
    std::vector<std::string> files;
    for (const auto &e : std::filesystem::directory_iterator(p, ec))
      if (e.path().extension() == ".so") files.push_back(e.path().string());
    std::sort(files.begin(), files.end());
    out.insert(out.end(), files.begin(), files.end());
  }
  return out;
}

/// "a, b" of a descriptor's id list, "" when empty.
std::string feature_list(const char *const *ids, uint32_t count) {
  std::string out;
  for (uint32_t i = 0; i < count; ++i)
    out += (i ? ", " : "") + std::string(ids[i]);
  return out;
}

int cmd_plugins(const std::vector<std::string> &paths) {
  PluginSet plugins;
  plugins.discover(paths);
  print_refusals(plugins);
  for (Kind kind : {Kind::Env, Kind::Algorithm, Kind::Sampler})
    for (const Plugin *p : plugins.of_kind(kind)) {
      std::printf("%-10s %-20s %-8s %s\n", kind_name(kind), p->id.c_str(),
                  p->desc->version, p->library->path.c_str());
      const std::string offers =
          feature_list(p->desc->offers, p->desc->offer_count);
      const std::string needs =
          feature_list(p->desc->needs, p->desc->need_count);
      if (!offers.empty()) std::printf("%-31s offers %s\n", "", offers.c_str());
      if (!needs.empty()) std::printf("%-31s needs  %s\n", "", needs.c_str());
    }
  // Where plugins come from, in the order they are searched.
  const std::string user = PluginSet::user_dir();
  std::error_code ec;
  std::printf("\nfolders: %s (built in)", PluginSet::builtin_dir().c_str());
  if (!user.empty())
    std::printf(", %s (per user%s)", user.c_str(),
                std::filesystem::is_directory(user, ec) ? "" : ", absent");
  std::printf(", then plugin_paths, --path and VMFER_PLUGIN_PATH\n");
  return 0;
}

void print_params(const vmfer_param_desc_t *params, uint32_t count) {
  if (count == 0) {
    std::printf("  no parameters\n");
    return;
  }
  // Columns as wide as their longest entry.
  std::size_t wn = 9, wt = 4, wd = 7;  // "parameter", "type", "default"
  for (uint32_t i = 0; i < count; ++i) {
    wn = std::max(wn, std::strlen(params[i].name));
    wt = std::max(wt, describe_type(params[i]).size());
    wd = std::max(wd, describe_default(params[i]).size());
  }
  const auto row = [&](const std::string &n, const std::string &t,
                       const std::string &d, const char *doc) {
    std::printf("  %-*s  %-*s  %-*s  %s\n", int(wn), n.c_str(), int(wt),
                t.c_str(), int(wd), d.c_str(), doc);
  };
  row("parameter", "type", "default", "doc");
  for (uint32_t i = 0; i < count; ++i)
    row(params[i].name, describe_type(params[i]), describe_default(params[i]),
        params[i].doc);
}

int cmd_describe(const std::string &id, const std::vector<std::string> &paths) {
  // The host's own tables.
  for (const auto &[name, schema] :
       {std::pair<const char *, const std::vector<vmfer_param_desc_t> *>{
            "run", &run_schema()},
        {"replay", &replay_schema()}}) {
    if (id != name) continue;
    std::printf("host table [%s]\n\n", name);
    print_params(schema->data(), uint32_t(schema->size()));
    std::printf(
        "\nThese defaults apply to every configuration, the built-in one "
        "included;\nthe built-in default (vmfer train without CONFIG) sets "
        "only the plugins:\nenv = pendulum, algorithm = td3, critic_sampler = "
        "uniform,\nactor_sampler = vmf-uncertainty (configs/default.toml).\n");
    return 0;
  }
  PluginSet plugins;
  plugins.discover(paths);
  print_refusals(plugins);
  const Plugin *found = nullptr;
  std::vector<std::string> all = {"run", "replay"};
  for (const auto &p : plugins.plugins()) {
    all.push_back(p.id);
    if (p.id == id) found = &p;
  }
  if (!found)
    throw ConfigError("no plugin '" + id + "'" + did_you_mean(id, all) +
                      "; available: " + join(all, ", "));
  const vmfer_plugin_desc_t *d = found->desc;
  std::printf("%s %s (%s) %s\n  %s\n  library: %s\n\n", kind_name(found->kind),
              d->id, d->name, d->version, d->description,
              found->library->path.c_str());
  const std::string offers = feature_list(d->offers, d->offer_count);
  const std::string needs = feature_list(d->needs, d->need_count);
  std::printf("  offers: %s\n  needs:  %s\n\n",
              offers.empty() ? "nothing" : offers.c_str(),
              needs.empty() ? "nothing" : needs.c_str());
  print_params(d->params, d->param_count);
  return 0;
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
      return cmd_train(config_path.empty()
                           ? std::nullopt
                           : std::optional<std::string>(config_path),
                       sets, out, resume_dir);
    if (*plugins_cmd) return cmd_plugins(paths);
    if (*describe_cmd) return cmd_describe(describe_id, paths);
    if (*report_cmd) return report_command(report_opt);
    if (*sweep_cmd) return sweep_command(sweep_opt);
    if (*render_cmd) return render_command(render_opt);
    if (*check_cmd)
      return check_libraries(expand_libraries(check_libs), check_timeout,
                             check_json);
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
