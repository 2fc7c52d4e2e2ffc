// The end of a sweep: what became of its runs, and the report of the
// finished ones (SweepOptions::report, which main.cpp sets to
// `vmfer report`; the sweep does not include the report command).
#include <cstdio>
#include <exception>
#include <filesystem>

#include "core/text.hpp"
#include "sweep/progress.hpp"

namespace fs = std::filesystem;

namespace vmfer::host::sweep {

namespace {

/// `vmfer report` of the finished and skipped runs into <sweep>/report.
void write_report(const Plan &plan, const Board &board, Progress &progress) {
  std::vector<std::string> inputs;
  for (std::size_t i = 0; i < board.records.size(); ++i)
    if (board.records[i].state == State::Finished ||
        board.records[i].state == State::Skipped)
      inputs.push_back(plan.dir(i));
  const std::string out = (fs::path(plan.out) / "report").string();
  progress.say("sweep: writing the report of " + std::to_string(inputs.size()) +
               (inputs.size() == 1 ? " run" : " runs") + " to " + out);
  int rc = 1;
  try {
    rc = plan.report(inputs, out);
  } catch (const std::exception &e) {
    std::fprintf(stderr, "vmfer: error: %s\n", e.what());
  }
  if (rc != 0)
    progress.say("sweep: the report failed (exit " + std::to_string(rc) +
                 "); the runs are kept; `vmfer sweep " + plan.file.path +
                 "` again writes it (finished runs are skipped)");
}

}  // namespace

int finish(const Plan &plan, const Board &board, bool interrupted,
           Clock::time_point begin, Progress &progress) {
  const std::size_t finished = board.count(State::Finished),
                    skipped = board.count(State::Skipped),
                    failed = board.count(State::Failed),
                    stopped = board.count(State::Interrupted),
                    pending = board.count(State::Pending);
  const double took =
      std::chrono::duration<double>(Clock::now() - begin).count();
  std::string t = "sweep: " + std::to_string(board.records.size()) +
                  " runs: " + std::to_string(finished + skipped) + " finished";
  if (skipped) t += " (" + std::to_string(skipped) + " before this sweep)";
  if (failed) t += ", " + std::to_string(failed) + " failed";
  if (stopped) t += ", " + std::to_string(stopped) + " interrupted";
  if (pending) t += ", " + std::to_string(pending) + " not started";
  t += "; " + duration_text(took) + " in all";
  progress.say(t);
  for (std::size_t i = 0; i < board.records.size(); ++i)
    if (board.records[i].state == State::Failed)
      progress.say("sweep: failed: " + plan.file.runs[i].name + " (" +
                   board.records[i].ending + "), log " + plan.log(i));
  if (stopped || pending)
    progress.say("sweep: the same command again resumes the sweep");
  if (!interrupted && finished + skipped > 0 && plan.report)
    write_report(plan, board, progress);
  if (interrupted || stopped || pending) return 130;
  return failed ? 1 : 0;
}

}  // namespace vmfer::host::sweep
