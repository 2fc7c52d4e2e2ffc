// `vmfer sweep`: every run of a grid as a `vmfer train` child process, on
// this machine's cores or, under mpirun/srun, on every rank's.
//
// Rank 0 (or the only process) reads the sweep file, resolves every run's
// configuration, looks at what each run folder already holds (finished:
// skipped; a checkpoint: resumed; anything else: moved aside and started
// afresh) and hands out the runs one at a time: to its own children and,
// under MPI, to the other ranks as they ask for work. It prints the progress
// of the whole sweep, the tail of the log of every failed run, and finally
// writes the report of the finished runs.
#include "sweep/sweep.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <deque>
#include <filesystem>
#include <map>
#include <memory>

#include "core/config.hpp"
#include "core/errors.hpp"
#include "core/loader.hpp"
#include "core/text.hpp"
#include "sweep/sweep_internal.hpp"

namespace fs = std::filesystem;

namespace vmfer::host {

namespace sweep {
namespace {

constexpr int kTickMs = 50;
constexpr std::size_t kTailLines = 15;
/// Plain progress: a status line at least this often while runs are going.
constexpr double kPlainStatusEvery = 300;
/// How often running runs' status.toml files are read for the ETA.
constexpr double kEtaEvery = 5;

/// Holds an exclusive flock on <sweep folder>/sweep.lock while alive, so
/// two sweeps never run the same folder at once.
class FolderLock {
 public:
  explicit FolderLock(const std::string &path) {
    fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd_ < 0)
      throw RunError(path + ": cannot open: " + std::strerror(errno));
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
  ~FolderLock() { ::close(fd_); }
  FolderLock(const FolderLock &) = delete;
  FolderLock &operator=(const FolderLock &) = delete;

 private:
  int fd_ = -1;
};

struct Plan {
  SweepFile file;
  std::string out;      ///< the sweep folder as shown
  std::string out_abs;  ///< and as given to the runs
  std::vector<toml::table> configs;
  std::vector<PriorState> prior;
  std::vector<int64_t> steps;  ///< run.steps of each run
  std::unique_ptr<FolderLock> lock;
  std::function<int(const std::vector<std::string> &, const std::string &)>
      report;  ///< SweepOptions::report

  std::string dir(std::size_t i) const {
    return (fs::path(out) / file.runs[i].name).string();
  }
  std::string dir_abs(std::size_t i) const {
    return (fs::path(out_abs) / file.runs[i].name).string();
  }
  std::string log(std::size_t i) const {
    return (fs::path(out) / "logs" / (file.runs[i].name + ".log")).string();
  }
  std::string log_abs(std::size_t i) const {
    return (fs::path(out_abs) / "logs" / (file.runs[i].name + ".log")).string();
  }
};

constexpr const char *kRunDir = "{run_dir}";

std::string default_out(const std::string &file) {
  std::string stem = fs::path(file).stem().string();  // table1.sweep
  const std::string suffix = ".sweep";
  if (stem.size() > suffix.size() &&
      stem.compare(stem.size() - suffix.size(), suffix.size(), suffix) == 0)
    stem.resize(stem.size() - suffix.size());
  return "sweeps/" + stem;
}

/// Reads, resolves and (unless dry) locks and classifies.
Plan make_plan(const SweepOptions &opt) {
  Plan p;
  p.file = read_sweep_file(opt.file);
  p.out = !opt.out.empty()      ? opt.out
          : !p.file.out.empty() ? p.file.out
                                : default_out(opt.file);
  p.out_abs = fs::absolute(p.out).lexically_normal().string();
  p.report = opt.report;
  // {run_dir} in an override stands for the run's own folder (absolute), so
  // that a file a plugin writes (the shooting task's action log) lands in it.
  for (std::size_t i = 0; i < p.file.runs.size(); ++i)
    for (Override &o : p.file.runs[i].sets) {
      const std::string dir = p.dir_abs(i);
      for (std::size_t at = 0;
           (at = o.text.find(kRunDir, at)) != std::string::npos;
           at += dir.size())
        o.text.replace(at, std::strlen(kRunDir), dir);
    }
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
  if (!errors.empty()) {
    for (std::size_t i = 0; i < errors.size() && i < 10; ++i)
      std::fprintf(stderr, "vmfer: error: %s\n", errors[i].c_str());
    throw ConfigError(std::to_string(errors.size()) + " run folder" +
                      (errors.size() == 1 ? "" : "s") + " in " + p.out +
                      " do not match the sweep; nothing was run");
  }
  return p;
}

std::string shell_word(const std::string &s) {
  if (!s.empty() &&
      s.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                          "0123456789._+-/=,:@") == std::string::npos)
    return s;
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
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

enum class State { Pending, Running, Finished, Failed, Interrupted, Skipped };

struct Record {
  State state = State::Pending;
  int rank = 0;
  Clock::time_point start;
  uint64_t log_offset = 0;
  int code = 0;
  double seconds = 0;
};

/// Schedules the runs of a plan on local children and, under MPI, on the
/// other ranks; reports progress; returns the exit code.
class Coordinator {
 public:
  Coordinator(Plan &plan, unsigned jobs, Remote *remote, int rank)
      : plan_(plan),
        jobs_(std::max(1u, jobs)),
        rank_(rank),
        records_(plan.file.runs.size()),
        live_(isatty(STDERR_FILENO) != 0),
        begin_(Clock::now()) {
#ifdef VMFER_HAVE_MPI
    remote_ = remote;
    if (remote_) {
      requests_.assign(std::size_t(remote_->workers()) + 1, 0);
      bye_.assign(std::size_t(remote_->workers()) + 1, false);
      bye_[0] = true;
    }
#else
    (void)remote;
#endif
  }

  int run() {
    prepare();
    {
      SignalCounter signals;
      loop(signals);
    }
    clear_line();
    return finish();
  }

 private:
  // ------------------------------------------------------------ set-up
  void prepare() {
    std::error_code ec;
    fs::create_directories(fs::path(plan_.out_abs) / "logs", ec);
    if (ec) throw RunError(plan_.out + "/logs: cannot create: " + ec.message());
    std::size_t workers = 1;
#ifdef VMFER_HAVE_MPI
    if (remote_) workers += std::size_t(remote_->workers());
#endif
    std::string where = workers > 1
                            ? std::to_string(workers) + " MPI ranks, " +
                                  std::to_string(jobs_) + " run" +
                                  (jobs_ == 1 ? "" : "s") + " at a time each"
                            : std::to_string(jobs_) + " run" +
                                  (jobs_ == 1 ? "" : "s") + " at a time";
    say("sweep " + plan_.file.path + ": " +
        std::to_string(plan_.file.runs.size()) + " runs in " + plan_.out +
        " (" + counts_text(plan_) + "); " + where);
    for (std::size_t i = 0; i < records_.size(); ++i) {
      const PriorState &p = plan_.prior[i];
      if (p.kind == Prior::Finished) {
        records_[i].state = State::Skipped;
        continue;
      }
      if (p.kind == Prior::Restart) {
        const std::string to = move_aside(plan_.dir_abs(i));
        say("sweep: " + plan_.file.runs[i].name + ": " + p.note +
            "; moved its folder to " +
            (fs::path(plan_.out) / fs::path(to).filename()).string() +
            ", starting afresh");
      }
      queue_.push_back(i);
    }
  }

  Job job(std::size_t i) const {
    Job j;
    j.index = i;
    j.name = plan_.file.runs[i].name;
    j.log = plan_.log_abs(i);
    j.args = {"train"};
    if (plan_.prior[i].kind == Prior::Resume) {
      j.args.push_back("--resume");
      j.args.push_back(plan_.dir_abs(i));
      return j;
    }
    const RunSpec &r = plan_.file.runs[i];
    if (!r.base.empty()) j.args.push_back(r.base);
    for (const std::string &s : all_sets(r)) {
      j.args.push_back("--set");
      j.args.push_back(s);
    }
    j.args.push_back("--out");
    j.args.push_back(plan_.dir_abs(i));
    return j;
  }

  // ------------------------------------------------------- the loop
  void loop(const SignalCounter &signals) {
    int handled = 0;
    while (true) {
      if (signals.count() > handled) {
        handled = signals.count();
        on_signal(signals.last());
      }
      for (const Outcome &o : children_.reap()) ended(o);
#ifdef VMFER_HAVE_MPI
      if (remote_) {
        for (const RemoteEvent &e : remote_->poll()) {
          if (e.kind == RemoteEvent::Result) {
            --remote_running_;
            ended(e.outcome);
          } else if (e.kind == RemoteEvent::Request) {
            requests_[std::size_t(e.rank)] += e.requests;
          } else {
            bye_[std::size_t(e.rank)] = true;
          }
        }
      }
#endif
      if (!interrupted_) {
        while (children_.size() < jobs_ && !queue_.empty()) start(pop(), 0);
#ifdef VMFER_HAVE_MPI
        if (remote_)
          for (std::size_t r = 1; r < requests_.size(); ++r)
            while (requests_[r] > 0 && !queue_.empty()) {
              --requests_[r];
              start(pop(), int(r));
            }
#endif
      }
#ifdef VMFER_HAVE_MPI
      if (remote_ && (interrupted_ || queue_.empty()))
        for (std::size_t r = 1; r < requests_.size(); ++r)
          for (; requests_[r] > 0; --requests_[r]) remote_->stop(int(r));
#endif
      tick();
      bool all_bye = true;
#ifdef VMFER_HAVE_MPI
      for (bool b : bye_) all_bye = all_bye && b;
#endif
      if (children_.size() == 0 && remote_running_ == 0 && all_bye &&
          (queue_.empty() || interrupted_))
        break;
      nap(kTickMs);
    }
  }

  std::size_t pop() {
    const std::size_t i = queue_.front();
    queue_.pop_front();
    return i;
  }

  void start(std::size_t i, int rank) {
    Record &r = records_[i];
    const Job j = job(i);
    r.state = State::Running;
    r.rank = rank;
    r.start = Clock::now();
    r.log_offset = file_size(j.log);
    const PriorState &p = plan_.prior[i];
    say("sweep: started " + j.name +
        (p.kind == Prior::Resume
             ? " (resuming at step " + std::to_string(p.step) + ")"
             : std::string()) +
        on(rank));
    if (rank == 0) {
      std::string error;
      if (!children_.start(j, rank_, &error)) {
        say("sweep: cannot start " + j.name + ": " + error);
        ended({i, kSpawnFailed, 0});
      }
    } else {
#ifdef VMFER_HAVE_MPI
      ++remote_running_;
      remote_->assign(rank, j);
#endif
    }
    running_max_ = std::max(running_max_, running());
  }

  std::string on(int rank) const {
    return rank_ >= 0 ? " on rank " + std::to_string(rank) : std::string();
  }

  void ended(const Outcome &o) {
    Record &r = records_[o.index];
    const std::string &name = plan_.file.runs[o.index].name;
    if (o.code == kNotStarted) {  // handed back by an interrupted rank
      r.state = State::Pending;
      queue_.push_front(o.index);
      return;
    }
    r.code = o.code;
    r.seconds = o.seconds;
    const std::string took = duration_text(o.seconds);
    if (o.code == 0) {
      r.state = State::Finished;
      const double steps = double(std::max<int64_t>(plan_.steps[o.index], 1));
      const double covered = 1.0 - double(plan_.prior[o.index].step) / steps;
      if (covered > 0.01) full_runs_.push_back(o.seconds / covered);
      say("sweep: finished " + name + " in " + took + on(r.rank));
    } else if (o.code == 130 || (killed_ && o.code == 128 + SIGKILL)) {
      r.state = State::Interrupted;
      say("sweep: interrupted " + name + " after " + took + on(r.rank));
    } else {
      r.state = State::Failed;
      std::string text = "sweep: FAILED " + name + " (exit " +
                         std::to_string(o.code) + ") after " + took +
                         on(r.rank) + "; the end of " + plan_.log(o.index) +
                         ":";
      for (const std::string &line :
           log_tail(plan_.log_abs(o.index), r.log_offset, kTailLines))
        text += "\n    " + line;
      say(text);
    }
    status_due_ = !live_;
  }

  void on_signal(int sig) {
    const int forward = signal_to_forward(sig);
    if (!interrupted_) {
      interrupted_ = true;
      const char *name = sig == SIGINT    ? "SIGINT"
                         : sig == SIGTERM ? "SIGTERM"
                                          : "SIGHUP";
      say(std::string("sweep: ") + name + ": " +
          (forward ? "stopping " : "Slurm stops ") + std::to_string(running()) +
          " running runs (each saves a checkpoint); no new run starts. A "
          "second signal kills them.");
      children_.signal_all(forward);
#ifdef VMFER_HAVE_MPI
      if (remote_)
        for (std::size_t r = 1; r < bye_.size(); ++r)
          if (!bye_[r]) remote_->signal(int(r), forward);
#endif
    } else if (!killed_) {
      killed_ = true;
      say("sweep: killing " + std::to_string(running()) + " running runs");
      children_.signal_all(SIGKILL);
#ifdef VMFER_HAVE_MPI
      if (remote_)
        for (std::size_t r = 1; r < bye_.size(); ++r)
          if (!bye_[r]) remote_->signal(int(r), SIGKILL);
#endif
    }
  }

  // ------------------------------------------------------- progress
  std::size_t running() const {
    return children_.size() + std::size_t(remote_running_);
  }

  std::size_t count(State s) const {
    return std::size_t(
        std::count_if(records_.begin(), records_.end(),
                      [&](const Record &r) { return r.state == s; }));
  }

  /// Seconds until the last run ends, from the durations of the runs
  /// finished in this sweep (scaled to whole runs), else from the progress
  /// of the running ones (their status.toml); < 0 when unknown.
  double estimate_eta() {
    const auto now = Clock::now();
    double full = -1;
    if (!full_runs_.empty()) {
      double sum = 0;
      for (double d : full_runs_) sum += d;
      full = sum / double(full_runs_.size());
    }
    std::map<std::size_t, double> done;  // fraction of the run done
    double projected = 0;
    int projections = 0;
    for (std::size_t i = 0; i < records_.size(); ++i) {
      if (records_[i].state != State::Running) continue;
      const double steps = double(std::max<int64_t>(plan_.steps[i], 1));
      const double elapsed =
          std::chrono::duration<double>(now - records_[i].start).count();
      const std::optional<Status> s = read_status(plan_.dir_abs(i));
      const double step0 = double(plan_.prior[i].step);
      if (s && s->step > 0) {
        done[i] = double(s->step) / steps;
        const double covered = (double(s->step) - step0) / steps;
        if (covered >= 0.01) {
          projected += elapsed / covered;
          ++projections;
        }
      } else {
        done[i] = step0 / steps + (full > 0 ? elapsed / full : 0);
      }
    }
    if (full < 0 && projections > 0) full = projected / projections;
    if (full < 0) return -1;
    double work = 0;
    for (std::size_t i : queue_)
      work += full * (1.0 - double(plan_.prior[i].step) /
                                double(std::max<int64_t>(plan_.steps[i], 1)));
    for (const auto &[i, f] : done) work += full * std::max(0.0, 1.0 - f);
    return work / double(std::max<std::size_t>(running_max_, 1));
  }

  std::string status_text() {
    const auto now = Clock::now();
    if (now - eta_time_ > std::chrono::duration<double>(kEtaEvery) ||
        eta_count_ != full_runs_.size()) {
      eta_ = estimate_eta();
      eta_time_ = now;
      eta_count_ = full_runs_.size();
    }
    const std::size_t total = records_.size();
    const std::size_t done = count(State::Finished) + count(State::Skipped);
    std::string t = "sweep: " + std::to_string(done) + "/" +
                    std::to_string(total) + " done, " +
                    std::to_string(running()) + " running, " +
                    std::to_string(count(State::Failed)) + " failed, ";
    if (const std::size_t i = count(State::Interrupted))
      t += std::to_string(i) + " interrupted, ";
    t += std::to_string(queue_.size()) + " left";
    if (running() + queue_.size() > 0)
      t += ", ETA " + (eta_ < 0 ? std::string("?") : duration_text(eta_));
    return t;
  }

  void status_line() {
    say(status_text());
    last_status_ = Clock::now();
  }

  void tick() {
    const auto now = Clock::now();
    if (status_due_) {
      status_due_ = false;
      status_line();
    }
    if (live_) {
      if (now - last_draw_ < std::chrono::milliseconds(500)) return;
      last_draw_ = now;
      const std::string line = status_text();
      std::fprintf(stderr, "\r\033[K%s", line.c_str());
      std::fflush(stderr);
      line_shown_ = true;
    } else if (running() > 0 &&
               now - last_status_ >
                   std::chrono::duration<double>(kPlainStatusEvery)) {
      status_line();
    }
  }

  void clear_line() {
    if (line_shown_) {
      std::fprintf(stderr, "\r\033[K");
      line_shown_ = false;
    }
  }

  void say(const std::string &text) {
    clear_line();
    std::fprintf(stderr, "%s\n", text.c_str());
    std::fflush(stderr);
  }

  // ------------------------------------------------------- the end
  int finish() {
    const std::size_t finished = count(State::Finished),
                      skipped = count(State::Skipped),
                      failed = count(State::Failed),
                      stopped = count(State::Interrupted),
                      pending = count(State::Pending);
    const double took =
        std::chrono::duration<double>(Clock::now() - begin_).count();
    std::string t = "sweep: " + std::to_string(records_.size()) +
                    " runs: " + std::to_string(finished + skipped) +
                    " finished";
    if (skipped) t += " (" + std::to_string(skipped) + " before this sweep)";
    if (failed) t += ", " + std::to_string(failed) + " failed";
    if (stopped) t += ", " + std::to_string(stopped) + " interrupted";
    if (pending) t += ", " + std::to_string(pending) + " not started";
    t += "; " + duration_text(took) + " in all";
    say(t);
    for (std::size_t i = 0; i < records_.size(); ++i)
      if (records_[i].state == State::Failed)
        say("sweep: failed: " + plan_.file.runs[i].name + " (exit " +
            std::to_string(records_[i].code) + "), log " + plan_.log(i));
    if (stopped || pending)
      say("sweep: the same command again resumes the sweep");

    if (!interrupted_ && finished + skipped > 0 && plan_.report) {
      std::vector<std::string> inputs;
      for (std::size_t i = 0; i < records_.size(); ++i)
        if (records_[i].state == State::Finished ||
            records_[i].state == State::Skipped)
          inputs.push_back(plan_.dir(i));
      const std::string out = (fs::path(plan_.out) / "report").string();
      say("sweep: writing the report of " + std::to_string(inputs.size()) +
          (inputs.size() == 1 ? " run" : " runs") + " to " + out);
      int rc = 1;
      try {
        rc = plan_.report(inputs, out);
      } catch (const std::exception &e) {
        std::fprintf(stderr, "vmfer: error: %s\n", e.what());
      }
      if (rc != 0)
        say("sweep: the report failed (exit " + std::to_string(rc) +
            "); the runs are kept; `vmfer sweep " + plan_.file.path +
            "` again writes it (finished runs are skipped)");
    }
    if (interrupted_ || stopped || pending) return 130;
    return failed ? 1 : 0;
  }

  Plan &plan_;
  unsigned jobs_;
  int rank_;  ///< -1 without MPI
  std::vector<Record> records_;
  std::deque<std::size_t> queue_;
  Children children_;
  int remote_running_ = 0;
#ifdef VMFER_HAVE_MPI
  Remote *remote_ = nullptr;
  std::vector<int> requests_;
  std::vector<bool> bye_;
#endif
  bool interrupted_ = false, killed_ = false, status_due_ = false;
  bool live_, line_shown_ = false;
  Clock::time_point begin_, last_draw_{}, last_status_{Clock::now()},
      eta_time_{};
  std::vector<double> full_runs_;  ///< seconds per whole run, measured
  std::size_t running_max_ = 0;
  double eta_ = -1;
  std::size_t eta_count_ = 0;
};

#ifdef VMFER_HAVE_MPI
int mpi_sweep(const SweepOptions &opt) {
  MpiSession mpi;
  const unsigned jobs = opt.jobs ? opt.jobs : 1;
  if (mpi.rank() != 0) {
    if (mpi_wait_go() != 0) return 0;  // rank 0 says why
    return mpi_worker(jobs, mpi.rank());
  }
  Plan plan;
  try {
    plan = make_plan(opt);
  } catch (const ConfigError &) {
    mpi_send_go(2);
    throw;
  } catch (...) {
    mpi_send_go(1);
    throw;
  }
  if (opt.dry_run) {
    mpi_send_go(1);
    return print_dry_run(plan);
  }
  mpi_send_go(0);
  Remote remote;
  int rc = 1;
  try {
    rc = Coordinator(plan, jobs, &remote, 0).run();
  } catch (const std::exception &e) {
    std::fprintf(stderr, "vmfer: error: %s\n", e.what());
    mpi_abort(1);
  }
  mpi_send_done();
  return rc;
}
#endif

}  // namespace
}  // namespace sweep

int sweep_command(const SweepOptions &options) {
  using namespace sweep;
  if (under_launcher()) {
#ifdef VMFER_HAVE_MPI
    return mpi_sweep(options);
#else
    if (launcher_size() > 1 || launcher_rank() > 0)
      throw ConfigError(
          "vmfer sweep was started by an MPI launcher (" +
          (launcher_size() > 0 ? std::to_string(launcher_size()) + " ranks"
                               : "rank " + std::to_string(launcher_rank())) +
          "), but this vmfer was built without MPI, so every rank would run "
          "the whole sweep; rebuild with Open MPI (libopenmpi-dev) or run "
          "`vmfer sweep` without the launcher");
#endif
  }
  Plan plan = make_plan(options);
  if (options.dry_run) return print_dry_run(plan);
  const unsigned jobs = options.jobs ? options.jobs : available_cpus();
  return Coordinator(plan, jobs, nullptr, -1).run();
}

}  // namespace vmfer::host
