// The scheduler of a sweep (scheduler.hpp): one loop that reaps the local
// children, hears the other ranks, and starts queued runs while there is
// room; the first signal stops the runs (each saves a checkpoint), the
// second kills them.
#include "sweep/scheduler.hpp"

#include <algorithm>
#include <filesystem>
#include <optional>

#include "core/errors.hpp"
#include "core/text.hpp"
#include "sweep/run_folder.hpp"

namespace fs = std::filesystem;

namespace vmfer::host::sweep {

namespace {

constexpr int kTickMs = 50;
constexpr std::size_t kTailLines = 15;

/// Why a run whose process exited 0 is not finished ("" when it is): the
/// run folder's status.toml is the trainer's word on it, and a process
/// can end with 0 without the trainer deciding it (a plugin that calls
/// exit(0) in the middle of a run).
std::string not_finished(const std::string &run_dir) {
  const std::optional<Status> s = read_status(run_dir);
  if (!s)
    return "the run folder has no readable status.toml: the run did not "
           "finish";
  if (s->state == "finished") return "";
  std::string at;
  if (s->steps > 0)
    at = " at step " + std::to_string(s->step) + " of " +
         std::to_string(s->steps);
  return "status.toml says '" + s->state + "'" + at +
         ": the run did not finish";
}

}  // namespace

Coordinator::Coordinator(Plan &plan, unsigned jobs, Remote *remote, int rank)
    : plan_(plan),
      jobs_(std::max(1u, jobs)),
      rank_(rank),
      begin_(Clock::now()),
      progress_(plan_, board_) {
  board_.records.resize(plan.file.runs.size());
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

int Coordinator::run() {
  prepare();
  {
    SignalCounter signals;
    loop(signals);
  }
  progress_.clear_line();
  return finish(plan_, board_, interrupted_, begin_, progress_);
}

void Coordinator::prepare() {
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
  progress_.say("sweep " + plan_.file.path + ": " +
                std::to_string(plan_.file.runs.size()) + " runs in " +
                plan_.out + " (" + counts_text(plan_) + "); " + where);
  for (std::size_t i = 0; i < board_.records.size(); ++i) {
    const PriorState &p = plan_.prior[i];
    if (p.kind == Prior::Finished) {
      board_.records[i].state = State::Skipped;
      continue;
    }
    if (p.kind == Prior::Restart) {
      const std::string to = move_aside(plan_.dir_abs(i));
      progress_.say("sweep: " + plan_.file.runs[i].name + ": " + p.note +
                    "; moved its folder to " +
                    (fs::path(plan_.out) / fs::path(to).filename()).string() +
                    ", starting afresh");
    }
    board_.queue.push_back(i);
  }
}

Job Coordinator::job(std::size_t i) const {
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

void Coordinator::loop(const SignalCounter &signals) {
  int handled = 0;
  while (true) {
    if (signals.count() > handled) {
      handled = signals.count();
      on_signal(signals.last());
    }
    for (const Outcome &o : children_.reap()) ended(o);
    hear_ranks();
    if (!interrupted_) {
      while (children_.size() < jobs_ && !board_.queue.empty()) start(pop(), 0);
      serve_ranks();
    }
    if (interrupted_ || board_.queue.empty()) release_ranks();
    progress_.tick(running());
    if (children_.size() == 0 && remote_running_ == 0 && ranks_gone() &&
        (board_.queue.empty() || interrupted_))
      break;
    nap(kTickMs);
  }
}

std::size_t Coordinator::pop() {
  const std::size_t i = board_.queue.front();
  board_.queue.pop_front();
  return i;
}

void Coordinator::start(std::size_t i, int rank) {
  Record &r = board_.records[i];
  const Job j = job(i);
  r.state = State::Running;
  r.rank = rank;
  r.start = Clock::now();
  r.log_offset = file_size(j.log);
  const PriorState &p = plan_.prior[i];
  progress_.say("sweep: started " + j.name +
                (p.kind == Prior::Resume
                     ? " (resuming at step " + std::to_string(p.step) + ")"
                     : std::string()) +
                on(rank));
  if (rank == 0) {
    std::string error;
    if (!children_.start(j, rank_, &error)) {
      progress_.say("sweep: cannot start " + j.name + ": " + error);
      ended({i, kSpawnFailed, 0});
    }
  } else {
#ifdef VMFER_HAVE_MPI
    ++remote_running_;
    remote_->assign(rank, j);
#endif
  }
  board_.running_max = std::max(board_.running_max, running());
}

std::string Coordinator::on(int rank) const {
  return rank_ >= 0 ? " on rank " + std::to_string(rank) : std::string();
}

void Coordinator::ended(const Outcome &o) {
  Record &r = board_.records[o.index];
  const std::string &name = plan_.file.runs[o.index].name;
  if (o.code == kNotStarted) {  // handed back by an interrupted rank
    r.state = State::Pending;
    board_.queue.push_front(o.index);
    return;
  }
  r.code = o.code;
  r.seconds = o.seconds;
  r.ending = "exit " + std::to_string(o.code);
  const std::string took = duration_text(o.seconds);
  const std::string unfinished =
      o.code == 0 ? not_finished(plan_.dir_abs(o.index)) : std::string();
  if (!unfinished.empty()) r.ending += ", but " + unfinished;
  if (o.code == 0 && unfinished.empty()) {
    r.state = State::Finished;
    const double steps = double(std::max<int64_t>(plan_.steps[o.index], 1));
    const double covered = 1.0 - double(plan_.prior[o.index].step) / steps;
    if (covered > 0.01) board_.full_runs.push_back(o.seconds / covered);
    progress_.say("sweep: finished " + name + " in " + took + on(r.rank));
  } else if (o.code == 130 || (killed_ && o.code == 128 + SIGKILL)) {
    r.state = State::Interrupted;
    progress_.say("sweep: interrupted " + name + " after " + took + on(r.rank));
  } else {
    r.state = State::Failed;
    std::string text = "sweep: FAILED " + name + " (" + r.ending + ") after " +
                       took + on(r.rank) + "; the end of " +
                       plan_.log(o.index) + ":";
    for (const std::string &line :
         log_tail(plan_.log_abs(o.index), r.log_offset, kTailLines))
      text += "\n    " + line;
    progress_.say(text);
  }
  progress_.run_ended();
}

void Coordinator::on_signal(int sig) {
  const int forward = signal_to_forward(sig);
  if (!interrupted_) {
    interrupted_ = true;
    const char *name = sig == SIGINT    ? "SIGINT"
                       : sig == SIGTERM ? "SIGTERM"
                                        : "SIGHUP";
    progress_.say(std::string("sweep: ") + name + ": " +
                  (forward ? "stopping " : "Slurm stops ") +
                  std::to_string(running()) +
                  " running runs (each saves a checkpoint); no new run "
                  "starts. A second signal kills them.");
    children_.signal_all(forward);
    signal_ranks(forward);
  } else if (!killed_) {
    killed_ = true;
    progress_.say("sweep: killing " + std::to_string(running()) +
                  " running runs");
    children_.signal_all(SIGKILL);
    signal_ranks(SIGKILL);
  }
}

std::size_t Coordinator::running() const {
  return children_.size() + std::size_t(remote_running_);
}

// ------------------------------------------------------- the other ranks

/// Results, requests and goodbyes from the other ranks.
void Coordinator::hear_ranks() {
#ifdef VMFER_HAVE_MPI
  if (!remote_) return;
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
#endif
}

/// A queued run for every request, while there are runs.
void Coordinator::serve_ranks() {
#ifdef VMFER_HAVE_MPI
  if (!remote_) return;
  for (std::size_t r = 1; r < requests_.size(); ++r)
    while (requests_[r] > 0 && !board_.queue.empty()) {
      --requests_[r];
      start(pop(), int(r));
    }
#endif
}

/// No run (a stop) for every request left: none will come.
void Coordinator::release_ranks() {
#ifdef VMFER_HAVE_MPI
  if (!remote_) return;
  for (std::size_t r = 1; r < requests_.size(); ++r)
    for (; requests_[r] > 0; --requests_[r]) remote_->stop(int(r));
#endif
}

/// Passes a signal on to the runs of every rank still there.
void Coordinator::signal_ranks(int sig) {
#ifdef VMFER_HAVE_MPI
  if (!remote_) return;
  for (std::size_t r = 1; r < bye_.size(); ++r)
    if (!bye_[r]) remote_->signal(int(r), sig);
#else
  (void)sig;
#endif
}

/// True when every other rank has said goodbye (always without MPI).
bool Coordinator::ranks_gone() const {
#ifdef VMFER_HAVE_MPI
  for (bool b : bye_)
    if (!b) return false;
#endif
  return true;
}

}  // namespace vmfer::host::sweep
