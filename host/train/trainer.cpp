#include "train/trainer.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <sstream>

#include "core/errors.hpp"
#include "core/guard.hpp"
#include "core/run_files.hpp"
#include "train/stages.hpp"

namespace fs = std::filesystem;

namespace vmfer::host {

namespace {

// --- signals
// ------------------------------------------------------------------

std::atomic<bool> g_interrupted{false};
// Set once the run folder is about to be made (or, resuming, exists): from
// then on a first signal stops the training at a step boundary; before,
// there is nothing to keep, and it ends the process at once.
std::atomic<bool> g_run_begun{false};

extern "C" void on_signal(int) {
  if (!g_run_begun.load()) {
    report_current_call("\nvmfer: interrupted before the run began, while");
    _exit(130);
  }
  if (g_interrupted.exchange(true)) {
    report_current_call(
        "\nvmfer: second interrupt: exiting at once, without a checkpoint, "
        "while");
    _exit(130);
  }
}

bool g_scope_held = false;

}  // namespace

InterruptScope::InterruptScope() {
  g_interrupted = false;
  g_run_begun = false;
  g_scope_held = true;
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, &old_int_);
  sigaction(SIGTERM, &sa, &old_term_);
}

InterruptScope::~InterruptScope() {
  sigaction(SIGINT, &old_int_, nullptr);
  sigaction(SIGTERM, &old_term_, nullptr);
  g_scope_held = false;
}

bool InterruptScope::held() { return g_scope_held; }

namespace {

// --- configuration comparison ---------------------------------------------

/// Keys that may differ between a run and its resumption.
bool ignored_on_resume(const std::string &key) {
  return key == "run.out" || key == "run.progress" || key == "plugin_paths";
}

void flatten(const toml::table &t, const std::string &prefix,
             std::map<std::string, std::string> &out) {
  for (const auto &[k, v] : t) {
    const std::string key = prefix.empty()
                                ? std::string(k.str())
                                : prefix + "." + std::string(k.str());
    if (const toml::table *sub = v.as_table()) {
      flatten(*sub, key, out);
      continue;
    }
    std::ostringstream s;
    v.visit([&](const auto &x) { s << x; });
    out[key] = s.str();
  }
}

/// "run.steps: 10000 in the checkpoint, 20000 now; ..." or "".
std::string config_differences(const toml::table &was, const toml::table &now) {
  std::map<std::string, std::string> a, b;
  flatten(was, "", a);
  flatten(now, "", b);
  std::string diff;
  const auto add = [&](const std::string &key, const std::string &x,
                       const std::string &y) {
    if (ignored_on_resume(key)) return;
    diff += (diff.empty() ? "" : "; ") + key + ": " + x +
            " in the checkpoint, " + y + " now";
  };
  for (const auto &[k, v] : a) {
    auto it = b.find(k);
    if (it == b.end())
      add(k, v, "absent");
    else if (it->second != v)
      add(k, v, it->second);
  }
  for (const auto &[k, v] : b)
    if (!a.count(k)) add(k, "absent", v);
  return diff;
}

std::string manifest_text(const Config &c, uint64_t step) {
  toml::table m;
  m.insert("format", int64_t(kCheckpointFormat));
  m.insert("vmfer", std::string(VMFER_VERSION));
  m.insert("step", int64_t(step));
  m.insert("steps", c.run.integer("steps"));
  toml::table plugins;
  for (const Part *part :
       {&c.env, &c.algorithm, &c.critic_sampler, &c.actor_sampler}) {
    const Part &p = *part;
    if (!p.plugin) continue;
    toml::table e;
    e.insert("id", p.plugin_id);
    e.insert("version", std::string(p.plugin->desc->version));
    e.insert("library", p.plugin->library->path);
    plugins.insert(p.section, std::move(e));
  }
  m.insert("plugins", std::move(plugins));
  std::ostringstream s;
  s << m;
  return s.str();
}

toml::table parse_section(const CheckpointReader &ck, const std::string &name) {
  const std::vector<uint8_t> bytes = ck.read(name);
  try {
    return toml::parse(std::string_view(
        reinterpret_cast<const char *>(bytes.data()), bytes.size()));
  } catch (const toml::parse_error &e) {
    throw ConfigError(ck.path() + ": the checkpoint's " + name +
                      " is unreadable: " + std::string(e.description()));
  }
}

std::string checkpoint_path(const std::string &dir) {
  return (fs::path(dir) / kCheckpointFile).string();
}

/// Whether dir holds anything but a lock file.
bool used_folder(const std::string &dir) {
  std::error_code ec;
  for (const auto &e : fs::directory_iterator(dir, ec))
    if (e.path().filename() != kLockFile) return true;
  return false;
}

/// An existing non-empty folder is never written into.
void refuse_used_folder(const std::string &dir) {
  std::error_code ec;
  if (fs::exists(dir, ec) && used_folder(dir))
    throw ConfigError(
        "run folder " + dir +
        " already exists and is not empty; choose another "
        "--out (or run.out)" +
        (fs::exists(fs::path(dir) / kCheckpointFile, ec)
             ? ", or continue it with `vmfer train --resume " + dir + "`"
             : ""));
}

// --- the trainer ----------------------------------------------------------

class Trainer {
 public:
  Trainer(const Config &c, std::string dir) : run_(c), dir_(std::move(dir)) {}

  /// A new run: makes the folder, then trains.
  int start();
  /// A resumed run: restores the checkpoint, then trains.
  int resume(const CheckpointReader &ck);
  /// Records a failure in log.txt and status.toml.
  void fail(const std::string &what);
  /// Records the loader's refusals in log.txt.
  void note_refusals(const std::vector<std::string> &refusals) {
    for (const auto &r : refusals)
      run_.log.write_file(VMFER_LOG_WARNING, "refused " + r);
  }
  /// Says that the folder's lock named a process that had ended.
  void note_lock(const RunLock &lock) {
    if (lock.stale_pid())
      run_.log.write(VMFER_LOG_WARNING, "",
                     "took over the stale lock of process " +
                         std::to_string(lock.stale_pid()) + " (" + dir_ + "/" +
                         kLockFile + "), which has ended");
  }

 private:
  void make_stages();
  int loop(uint64_t first);
  /// Writes a checkpoint, unless a plugin cannot save its state (then the
  /// run goes on without checkpoints, with a warning).
  void checkpoint(uint64_t done);
  void write_checkpoint(uint64_t done);
  void status(const std::string &state, uint64_t step,
              const std::string &message = "");

  std::optional<RunLock> lock_;  // a new run's, held until the last
  Run run_;
  std::string dir_;
  std::unique_ptr<Collector> collect_;
  std::unique_ptr<Learner> learn_;
  std::unique_ptr<Evaluator> evaluate_;
  std::unique_ptr<Recorder> record_;
  uint64_t step_ = 0;  // steps done
  bool folder_ready_ = false;
  bool no_checkpoints_ = false;
};

void Trainer::status(const std::string &state, uint64_t step,
                     const std::string &message) {
  write_status(dir_, state, step, run_.settings.steps, message);
}

void Trainer::fail(const std::string &what) {
  if (!folder_ready_) return;
  run_.log.write_file(VMFER_LOG_ERROR, what);
  try {
    status("failed", step_, what);
  } catch (const std::exception &) {
    // Reporting the original failure matters more.
  }
}

void Trainer::make_stages() {
  collect_ = std::make_unique<Collector>(run_);
  learn_ = std::make_unique<Learner>(run_);
  evaluate_ = std::make_unique<Evaluator>(run_);
  record_ = std::make_unique<Recorder>(run_, dir_);
}

int Trainer::start() {
  // The folder is made only now that every instance exists; an existing
  // non-empty folder is never touched.
  refuse_used_folder(dir_);
  g_run_begun = true;  // a signal from here on stops at a step boundary
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (ec)
    throw RunError(dir_ + ": cannot create the run folder: " + ec.message());
  // Owned from here on; filled by another process meanwhile, it is left.
  lock_.emplace(dir_);
  refuse_used_folder(dir_);
  note_lock(*lock_);
  {
    std::ofstream f(fs::path(dir_) / "config.toml");
    f << config_text(run_.cfg);
    if (!f)
      throw RunError(dir_ +
                     "/config.toml: cannot write: " + std::strerror(errno));
  }
  run_.log.open((fs::path(dir_) / "log.txt").string());
  folder_ready_ = true;
  status("running", 0);
  make_stages();
  collect_->start();
  const Config &c = run_.cfg;
  run_.log.write(VMFER_LOG_INFO, "",
                 "training " + c.algorithm.plugin_id + " on " +
                     c.env.plugin_id + " for " +
                     std::to_string(run_.settings.steps) +
                     " steps (critic sampler " + c.critic_sampler.plugin_id +
                     ", actor sampler " + c.actor_sampler.plugin_id + ", " +
                     std::to_string(run_.updates_per_step) +
                     " updates/step); run folder " + dir_);
  return loop(0);
}

int Trainer::resume(const CheckpointReader &ck) {
  g_run_begun = true;  // the folder and its checkpoint exist
  const toml::table manifest = parse_section(ck, "manifest");
  const uint64_t done = uint64_t(manifest["step"].value_or(int64_t(-1)));
  if (done > run_.settings.steps)
    throw ConfigError(ck.path() + ": the checkpoint's step is out of range");
  run_.log.open((fs::path(dir_) / "log.txt").string());
  folder_ready_ = true;
  step_ = done;
  make_stages();
  // Plugins first (their create() has run), then the host's own state.
  run_.env->load(ck.read("env"));
  run_.eval_env->load(ck.read("eval_env"));
  run_.alg->load(ck.read("algorithm"));
  run_.critic->load(ck.read("critic_sampler"));
  if (run_.actor) run_.actor->load(ck.read("actor_sampler"));
  run_.replay->load(ck);
  if (run_.her) run_.her->load(ck);
  const std::vector<uint8_t> host = ck.read("host");
  StateIn in(host, "host");
  if (in.get<uint64_t>() != done)
    throw ConfigError(ck.path() + ": the checkpoint is inconsistent (step)");
  collect_->load(in);
  learn_->load(in);
  record_->load(in);
  in.finish();
  record_->set_session_start(done);
  status("running", done);
  run_.log.write(VMFER_LOG_INFO, "",
                 "resumed " + dir_ + " at step " + std::to_string(done) + "/" +
                     std::to_string(run_.settings.steps));
  if (done == run_.settings.steps) {
    run_.log.write(VMFER_LOG_INFO, "", "the run had already finished");
    status("finished", done);
    return 0;
  }
  return loop(done);
}

void Trainer::checkpoint(uint64_t done) {
  if (no_checkpoints_) return;
  try {
    write_checkpoint(done);
  } catch (const SaveUnsupported &e) {
    no_checkpoints_ = true;
    run_.log.write(VMFER_LOG_WARNING, "",
                   std::string("this run cannot be checkpointed: ") + e.what());
  }
}

void Trainer::write_checkpoint(uint64_t done) {
  const auto t0 = std::chrono::steady_clock::now();
  CheckpointWriter w(dir_);
  const std::string manifest = manifest_text(run_.cfg, done);
  w.section("manifest", manifest.data(), manifest.size());
  const std::string cfg = config_text(run_.cfg);
  w.section("config", cfg.data(), cfg.size());
  StateOut host;
  host.put(done);
  collect_->save(host);
  learn_->save(host);
  record_->save(host);
  w.section("host", host.bytes());
  run_.replay->save(w);
  if (run_.her) run_.her->save(w);
  w.section("env", run_.env->save());
  w.section("eval_env", run_.eval_env->save());
  w.section("algorithm", run_.alg->save());
  w.section("critic_sampler", run_.critic->save());
  if (run_.actor) w.section("actor_sampler", run_.actor->save());
  const uint64_t bytes = w.commit();
  const double s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
          .count();
  run_.log.write_file(VMFER_LOG_INFO,
                      "checkpoint at step " + std::to_string(done) + ": " +
                          format_number("%.1f", double(bytes) / 1e6) +
                          " MB in " + format_number("%.2f", s) + " s");
}

int Trainer::loop(uint64_t first) {
  const Settings &s = run_.settings;
  uint64_t step = first;
  for (; step < s.steps && !g_interrupted; ++step) {
    record_->episode(collect_->step(step));
    if (step + 1 >= s.warmup && run_.replay->size() >= 1)
      for (uint32_t u = 0; u < run_.updates_per_step; ++u)
        learn_->gradient_step(run_.progress(step + 1));
    const uint64_t done = step + 1;
    step_ = done;
    if (s.eval_episodes > 0 && s.eval_every > 0 && done % s.eval_every == 0)
      record_->evaluation(evaluate_->evaluate(done));
    if (done % s.log_every == 0) record_->log_row(done, *learn_);
    if (s.checkpoint_every > 0 && done % s.checkpoint_every == 0 &&
        done < s.steps) {
      checkpoint(done);
      status("running", done);
    }
    record_->progress(done, false);
  }
  step_ = step;

  const bool interrupted = g_interrupted.load();
  if (!interrupted) {
    if (s.eval_episodes > 0 && record_->last_eval_step() != step)
      record_->evaluation(evaluate_->evaluate(step));
    if (record_->last_log_step() != step) record_->log_row(step, *learn_);
  }
  record_->clear_line();
  // Interrupted runs keep the partial interval in the checkpoint, not in
  // train.csv, so a resumed run writes exactly the rows of an uninterrupted
  // one.
  checkpoint(step);
  status(interrupted ? "interrupted" : "finished", step);
  if (run_.metrics.dropped_non_finite())
    run_.log.write(VMFER_LOG_WARNING, "",
                   std::to_string(run_.metrics.dropped_non_finite()) +
                       " non-finite metric values were dropped");
  const double t = record_->elapsed();
  const std::string summary =
      std::string(interrupted ? "interrupted" : "finished") + " after " +
      std::to_string(step) + " steps in " + format_number("%.0f", t) + " s (" +
      std::to_string(learn_->critic_updates()) + " critic and " +
      std::to_string(learn_->actor_updates()) + " actor updates)" +
      (std::isnan(record_->last_eval())
           ? ""
           : "; last evaluation return " +
                 format_number("%.2f", record_->last_eval())) +
      "; results in " + dir_ +
      (interrupted ? "; continue with `vmfer train --resume " + dir_ + "`"
                   : "");
  run_.log.write(VMFER_LOG_INFO, "", summary);
  return interrupted ? 130 : 0;
}

}  // namespace

std::string run_folder(const Config &c, const std::string &out_override) {
  if (!out_override.empty()) return out_override;
  if (!c.run.string("out").empty()) return c.run.string("out");
  char stamp[32];
  const std::time_t t = std::time(nullptr);
  std::strftime(stamp, sizeof stamp, "%Y%m%d-%H%M%S", std::localtime(&t));
  std::string base = std::string("runs/") + stamp + "-" + c.env.plugin_id +
                     "-" + c.algorithm.plugin_id + "-s" +
                     std::to_string(c.run.integer("seed"));
  std::string dir = base;
  for (int i = 2; fs::exists(dir); ++i) dir = base + "-" + std::to_string(i);
  return dir;
}

int train(const Config &config, const std::string &run_dir,
          const std::vector<std::string> &refusals) {
  refuse_used_folder(run_dir);  // before the instances: fail fast
  std::optional<InterruptScope> signals;
  if (!InterruptScope::held()) signals.emplace();
  Trainer t(config, run_dir);
  t.note_refusals(refusals);
  try {
    return t.start();
  } catch (const std::exception &e) {
    t.fail(e.what());
    throw;
  }
}

void check_resumable(const std::string &run_dir, const PluginSet &plugins) {
  std::error_code ec;
  if (!fs::is_directory(run_dir, ec))
    throw ConfigError("--resume " + run_dir + ": no such run folder");
  const CheckpointReader ck(checkpoint_path(run_dir));
  const toml::table manifest = parse_section(ck, "manifest");
  if (const toml::table *ps = manifest["plugins"].as_table())
    for (const auto &[part, node] : *ps) {
      const toml::table *e = node.as_table();
      if (!e) continue;
      const std::string id = (*e)["id"].value_or(std::string());
      const std::string version = (*e)["version"].value_or(std::string());
      const std::string library = (*e)["library"].value_or(std::string());
      const Plugin *found = nullptr;
      for (const auto &p : plugins.plugins())
        if (p.id == id) found = &p;
      if (!found)
        throw ConfigError(ck.path() + ": the run's " + std::string(part.str()) +
                          " '" + id + "' " + version + " (" + library +
                          ") is not found; add its folder to plugin_paths "
                          "or VMFER_PLUGIN_PATH");
      if (version != found->desc->version)
        throw ConfigError(ck.path() + ": the run's " + std::string(part.str()) +
                          " '" + id + "' was version " + version +
                          ", but the plugin found is version " +
                          found->desc->version + " (" + found->library->path +
                          "); a checkpoint resumes only with the same version");
    }
}

int resume(const Config &config, const std::string &run_dir,
           const std::vector<std::string> &refusals, const PluginSet *plugins) {
  // Owned before the checkpoint is read, until the run has ended.
  const RunLock lock(run_dir);
  const CheckpointReader ck(checkpoint_path(run_dir));
  const toml::table was = parse_section(ck, "config");
  const toml::table now = config.to_toml();
  std::string diff = config_differences(was, now);
  if (!diff.empty() && plugins) {
    try {
      std::ostringstream text;
      text << was;
      const Document doc =
          parse_document(text.str(), checkpoint_path(run_dir), {});
      if (config_differences(resolve(doc, *plugins).to_toml(), now).empty())
        diff.clear();
    } catch (const ConfigError &) {
      // It no longer resolves: the difference found first stands.
    }
  }
  if (!diff.empty())
    throw ConfigError("--resume " + run_dir +
                      ": the configuration differs from the one the "
                      "checkpoint was written with: " +
                      diff);
  // A plugin that crashes while it is created is named in log.txt too.
  const int log_fd = ::open((fs::path(run_dir) / "log.txt").c_str(),
                            O_WRONLY | O_APPEND | O_NOFOLLOW | O_CLOEXEC);
  set_fault_log_fd(log_fd);
  struct CloseLog {
    int fd;
    ~CloseLog() {
      set_fault_log_fd(-1);
      if (fd >= 0) ::close(fd);
    }
  } close_log{log_fd};
  std::optional<InterruptScope> signals;
  if (!InterruptScope::held()) signals.emplace();
  Trainer t(config, run_dir);
  t.note_refusals(refusals);
  t.note_lock(lock);
  try {
    return t.resume(ck);
  } catch (const ConfigError &) {
    throw;  // the run is as it was: still resumable once corrected
  } catch (const std::exception &e) {
    t.fail(e.what());
    throw;
  }
}

}  // namespace vmfer::host
