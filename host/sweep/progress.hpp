// What the sweep knows of its runs while it goes (the Board: the scheduler
// writes it) and what it prints about them: the progress (a live status
// line on a terminal, else a status line now and then, with an ETA) and,
// at the end, the summary and the report of the finished runs.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <string>
#include <vector>

#include "sweep/children.hpp"
#include "sweep/plan.hpp"

namespace vmfer::host::sweep {

enum class State { Pending, Running, Finished, Failed, Interrupted, Skipped };

/// One run during the sweep.
struct Record {
  State state = State::Pending;
  int rank = 0;
  Clock::time_point start;
  uint64_t log_offset = 0;
  int code = 0;
  double seconds = 0;
  /// How a failed run ended: "exit 1", or "exit 0, but status.toml says
  /// 'running' at step 0 of 300" for a process that ended without the
  /// host finishing the run.
  std::string ending;
};

struct Board {
  std::vector<Record> records;    ///< one per run of the plan
  std::deque<std::size_t> queue;  ///< runs waiting to start, in order
  std::vector<double> full_runs;  ///< seconds per whole run, measured
  std::size_t running_max = 0;    ///< the most runs going at once

  std::size_t count(State s) const;
};

/// The messages of the sweep on stderr, and its status line.
class Progress {
 public:
  Progress(const Plan &plan, const Board &board);

  /// A message on a line of its own (the live status line cleared first).
  void say(const std::string &text);
  /// Once per scheduling round: the status line when it is due (redrawn
  /// twice a second on a terminal, else every few minutes and after a run
  /// ended).
  void tick(std::size_t running);
  /// A run ended: without a terminal, a status line at the next tick.
  void run_ended() { status_due_ = !live_; }
  /// Clears the live status line, if shown.
  void clear_line();

 private:
  double estimate_eta();
  std::string status_text(std::size_t running);
  void status_line(std::size_t running);

  const Plan &plan_;
  const Board &board_;
  bool live_, line_shown_ = false, status_due_ = false;
  Clock::time_point last_draw_{}, last_status_{Clock::now()}, eta_time_{};
  double eta_ = -1;
  std::size_t eta_count_ = 0;
};

/// The summary of the sweep (begun at `begin`), the failed runs' logs, and
/// unless it was interrupted the report of the finished runs. Returns the
/// sweep's exit code: 130 when interrupted or runs are left, 1 when a run
/// failed, else 0.
int finish(const Plan &plan, const Board &board, bool interrupted,
           Clock::time_point begin, Progress &progress);

}  // namespace vmfer::host::sweep
