// The progress of a sweep: the status line and its ETA.
#include "sweep/progress.hpp"

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <map>
#include <optional>

#include "core/text.hpp"

namespace vmfer::host::sweep {

namespace {

/// Plain progress: a status line at least this often while runs are going.
constexpr double kPlainStatusEvery = 300;
/// How often running runs' status.toml files are read for the ETA.
constexpr double kEtaEvery = 5;

}  // namespace

std::size_t Board::count(State s) const {
  return std::size_t(
      std::count_if(records.begin(), records.end(),
                    [&](const Record &r) { return r.state == s; }));
}

Progress::Progress(const Plan &plan, const Board &board)
    : plan_(plan), board_(board), live_(isatty(STDERR_FILENO) != 0) {}

/// Seconds until the last run ends, from the durations of the runs
/// finished in this sweep (scaled to whole runs), else from the progress
/// of the running ones (their status.toml); < 0 when unknown.
double Progress::estimate_eta() {
  const auto now = Clock::now();
  double full = -1;
  if (!board_.full_runs.empty()) {
    double sum = 0;
    for (double d : board_.full_runs) sum += d;
    full = sum / double(board_.full_runs.size());
  }
  std::map<std::size_t, double> done;  // fraction of the run done
  double projected = 0;
  int projections = 0;
  for (std::size_t i = 0; i < board_.records.size(); ++i) {
    if (board_.records[i].state != State::Running) continue;
    const double steps = double(std::max<int64_t>(plan_.steps[i], 1));
    const double elapsed =
        std::chrono::duration<double>(now - board_.records[i].start).count();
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
  for (std::size_t i : board_.queue)
    work += full * (1.0 - double(plan_.prior[i].step) /
                              double(std::max<int64_t>(plan_.steps[i], 1)));
  for (const auto &[i, f] : done) work += full * std::max(0.0, 1.0 - f);
  return work / double(std::max<std::size_t>(board_.running_max, 1));
}

std::string Progress::status_text(std::size_t running) {
  const auto now = Clock::now();
  if (now - eta_time_ > std::chrono::duration<double>(kEtaEvery) ||
      eta_count_ != board_.full_runs.size()) {
    eta_ = estimate_eta();
    eta_time_ = now;
    eta_count_ = board_.full_runs.size();
  }
  const std::size_t total = board_.records.size();
  const std::size_t done =
      board_.count(State::Finished) + board_.count(State::Skipped);
  std::string t = "sweep: " + std::to_string(done) + "/" +
                  std::to_string(total) + " done, " + std::to_string(running) +
                  " running, " + std::to_string(board_.count(State::Failed)) +
                  " failed, ";
  if (const std::size_t i = board_.count(State::Interrupted))
    t += std::to_string(i) + " interrupted, ";
  t += std::to_string(board_.queue.size()) + " left";
  if (running + board_.queue.size() > 0)
    t += ", ETA " + (eta_ < 0 ? std::string("?") : duration_text(eta_));
  return t;
}

void Progress::status_line(std::size_t running) {
  say(status_text(running));
  last_status_ = Clock::now();
}

void Progress::tick(std::size_t running) {
  const auto now = Clock::now();
  if (status_due_) {
    status_due_ = false;
    status_line(running);
  }
  if (live_) {
    if (now - last_draw_ < std::chrono::milliseconds(500)) return;
    last_draw_ = now;
    const std::string line = status_text(running);
    std::fprintf(stderr, "\r\033[K%s", line.c_str());
    std::fflush(stderr);
    line_shown_ = true;
  } else if (running > 0 && now - last_status_ > std::chrono::duration<double>(
                                                     kPlainStatusEvery)) {
    status_line(running);
  }
}

void Progress::clear_line() {
  if (line_shown_) {
    std::fprintf(stderr, "\r\033[K");
    line_shown_ = false;
  }
}

void Progress::say(const std::string &text) {
  clear_line();
  std::fprintf(stderr, "%s\n", text.c_str());
  std::fflush(stderr);
}

}  // namespace vmfer::host::sweep
