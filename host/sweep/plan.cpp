// The plan of a sweep: the sweep file read, {run_dir} filled in, every run
// resolved, the sweep folder locked and every run folder classified.
#include "sweep/plan.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <optional>

#include "core/config.hpp"
#include "core/errors.hpp"
#include "core/loader.hpp"
#include "core/text.hpp"
#include "sweep/children.hpp"

namespace fs = std::filesystem;

namespace vmfer::host::sweep {

FolderLock::FolderLock(const std::string &path) {
  fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) throw RunError(path + ": cannot open: " + std::strerror(errno));
  if (flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    char buf[256] = "";
    const ssize_t n = pread(fd_, buf, sizeof buf - 1, 0);
    std::string holder = n > 0 ? std::string(buf, std::size_t(n)) : "";
    while (!holder.empty() && holder.back() == '\n') holder.pop_back();
    ::close(fd_);
    throw ConfigError(fs::path(path).parent_path().string() +
                      ": another vmfer sweep is running in this folder" +
                      (holder.empty() ? std::string() : " (" + holder + ")"));
  }
  char host[256] = "";
  gethostname(host, sizeof host - 1);
  const std::string me =
      "pid " + std::to_string(getpid()) + " on " + std::string(host) + "\n";
  if (ftruncate(fd_, 0) == 0) {
    ssize_t unused = pwrite(fd_, me.data(), me.size(), 0);
    (void)unused;
  }
}

FolderLock::~FolderLock() { ::close(fd_); }

std::string Plan::dir(std::size_t i) const {
  return (fs::path(out) / file.runs[i].name).string();
}
std::string Plan::dir_abs(std::size_t i) const {
  return (fs::path(out_abs) / file.runs[i].name).string();
}
std::string Plan::log(std::size_t i) const {
  return (fs::path(out) / "logs" / (file.runs[i].name + ".log")).string();
}
std::string Plan::log_abs(std::size_t i) const {
  return (fs::path(out_abs) / "logs" / (file.runs[i].name + ".log")).string();
}

namespace {

constexpr const char *kRunDir = "{run_dir}";

std::string default_out(const std::string &file) {
  std::string stem = fs::path(file).stem().string();  // table1.sweep
  const std::string suffix = ".sweep";
  if (stem.size() > suffix.size() &&
      stem.compare(stem.size() - suffix.size(), suffix.size(), suffix) == 0)
    stem.resize(stem.size() - suffix.size());
  return "sweeps/" + stem;
}

/// {run_dir} in an override stands for the run's own folder (absolute), so
/// that a file a plugin writes (the shooting task's action log) lands in it.
void fill_in_run_dirs(Plan &p) {
  for (std::size_t i = 0; i < p.file.runs.size(); ++i)
    for (Override &o : p.file.runs[i].sets) {
      const std::string dir = p.dir_abs(i);
      for (std::size_t at = 0;
           (at = o.text.find(kRunDir, at)) != std::string::npos;
           at += dir.size())
        o.text.replace(at, std::strlen(kRunDir), dir);
    }
}

/// What every run folder holds; a folder of another run stops the sweep
/// (the first ten such folders are named).
void classify_folders(Plan &p) {
  std::vector<std::string> errors;
  std::map<std::vector<std::string>, std::unique_ptr<PluginSet>> plugin_sets;
  const Normalizer normalize =
      [&](const std::string &path) -> std::optional<toml::table> {
    try {
      const Document doc = load_document(path, {});
      std::unique_ptr<PluginSet> &plugins = plugin_sets[plugin_paths(doc)];
      if (!plugins) {
        plugins = std::make_unique<PluginSet>();
        plugins->discover(plugin_paths(doc));
      }
      return resolve(doc, *plugins).to_toml();
    } catch (const ConfigError &) {
      return std::nullopt;
    }
  };
  for (std::size_t i = 0; i < p.file.runs.size(); ++i) {
    p.steps.push_back(p.configs[i]["run"]["steps"].value_or(int64_t(0)));
    try {
      p.prior.push_back(classify(p.dir(i), p.configs[i], normalize));
    } catch (const ConfigError &e) {
      errors.push_back(e.what());
      p.prior.push_back({});
    }
  }
  if (errors.empty()) return;
  for (std::size_t i = 0; i < errors.size() && i < 10; ++i)
    std::fprintf(stderr, "vmfer: error: %s\n", errors[i].c_str());
  throw ConfigError(std::to_string(errors.size()) + " run folder" +
                    (errors.size() == 1 ? "" : "s") + " in " + p.out +
                    " do not match the sweep; nothing was run");
}

std::string prior_text(const PriorState &p) {
  switch (p.kind) {
    case Prior::New:
      return "new";
    case Prior::Finished:
      return "finished";
    case Prior::Resume:
      return "resume at step " + std::to_string(p.step);
    case Prior::Restart:
      return "restart (" + p.note + ")";
  }
  return "";
}

}  // namespace

Plan make_plan(const SweepOptions &opt) {
  Plan p;
  p.file = read_sweep_file(opt.file);
  p.out = !opt.out.empty()      ? opt.out
          : !p.file.out.empty() ? p.file.out
                                : default_out(opt.file);
  p.out_abs = fs::absolute(p.out).lexically_normal().string();
  p.report = opt.report;
  fill_in_run_dirs(p);
  p.configs = validate_runs(p.file);
  if (!opt.dry_run) {
    std::error_code ec;
    fs::create_directories(p.out_abs, ec);
    if (ec)
      throw RunError(p.out +
                     ": cannot create the sweep folder: " + ec.message());
    p.lock = std::make_unique<FolderLock>(
        (fs::path(p.out_abs) / "sweep.lock").string());
  }
  classify_folders(p);
  return p;
}

std::string counts_text(const Plan &p) {
  std::size_t n[4] = {0, 0, 0, 0};
  for (const PriorState &s : p.prior) ++n[int(s.kind)];
  std::vector<std::string> parts;
  if (n[int(Prior::New)])
    parts.push_back(std::to_string(n[int(Prior::New)]) + " new");
  if (n[int(Prior::Finished)])
    parts.push_back(std::to_string(n[int(Prior::Finished)]) +
                    " finished before (skipped)");
  if (n[int(Prior::Resume)])
    parts.push_back(std::to_string(n[int(Prior::Resume)]) + " to resume");
  if (n[int(Prior::Restart)])
    parts.push_back(std::to_string(n[int(Prior::Restart)]) +
                    " to restart (their folders are moved aside)");
  return join(parts, ", ");
}

int print_dry_run(const Plan &p) {
  std::size_t name_w = 4, state_w = 5, dir_w = 6;
  for (std::size_t i = 0; i < p.file.runs.size(); ++i) {
    name_w = std::max(name_w, p.file.runs[i].name.size());
    state_w = std::max(state_w, prior_text(p.prior[i]).size());
    dir_w = std::max(dir_w, p.dir(i).size());
  }
  std::printf("sweep %s: %zu runs in %s\n", p.file.path.c_str(),
              p.file.runs.size(), p.out.c_str());
  if (!p.file.runs.empty() && p.file.runs[0].common > 0) {
    std::string common;
    for (std::size_t k = 0; k < p.file.runs[0].common; ++k)
      common += " --set " + shell_word(p.file.runs[0].sets[k].text);
    std::printf("every run:%s\n", common.c_str());
  }
  std::printf("%-*s  %-*s  %-*s  %s\n", int(name_w), "run", int(state_w),
              "state", int(dir_w), "folder", "configuration and overrides");
  for (std::size_t i = 0; i < p.file.runs.size(); ++i) {
    const RunSpec &r = p.file.runs[i];
    std::string what = r.base.empty() ? "(built-in default)" : r.base_shown;
    for (std::size_t k = r.common; k < r.sets.size(); ++k)
      what += " --set " + shell_word(r.sets[k].text);
    std::printf("%-*s  %-*s  %-*s  %s\n", int(name_w), r.name.c_str(),
                int(state_w), prior_text(p.prior[i]).c_str(), int(dir_w),
                p.dir(i).c_str(), what.c_str());
  }
  std::printf(
      "%zu runs: %s. Each is `vmfer train CONFIG --set %s [overrides] --set "
      "%s --out FOLDER`, its output in %s/logs/<run>.log; every "
      "configuration resolved.\n",
      p.file.runs.size(), counts_text(p).c_str(),
      host_sets_before().front().c_str(), host_sets_after().front().c_str(),
      p.out.c_str());
  return 0;
}

}  // namespace vmfer::host::sweep
