// Reading run folders for `vmfer report`: finding them, their configuration,
// their state (status.toml, or log.txt for older runs) and their CSV files.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "report/csv.hpp"

namespace vmfer::host::report {

/// The run folders under the inputs: an input holding config.toml is a run
/// folder, any other folder is searched recursively (a run folder's own
/// subfolders are not). Sorted, each folder once. Throws ConfigError for a
/// missing input or when no run folder is found.
std::vector<std::string> find_run_folders(
    const std::vector<std::string> &inputs);

enum class State {
  Finished,
  Running,      ///< status.toml says running (or the process was killed)
  Interrupted,  ///< stopped by SIGINT/SIGTERM
  Failed,
  Unfinished,  ///< no status.toml and no "finished after" in log.txt
  Unreadable,  ///< status.toml, eval.csv missing or malformed
  NoEvaluations,
  /// The steps of eval.csv or train.csv repeat or go back (two processes
  /// wrote the folder at once)
  Disordered,
};

const char *state_name(State s);

struct Run {
  std::string dir;
  // From config.toml.
  std::string task, algorithm, critic, actor;
  int64_t seed = 0;
  /// Every key of config.toml as "table.key" -> value in TOML syntax.
  std::map<std::string, std::string> settings;
  /// A setting as a number (fallback when missing or not a number), or as
  /// text ("" when missing).
  double setting_real(const std::string &key, double fallback) const;
  std::string setting_text(const std::string &key) const;

  State state = State::Unreadable;
  std::string detail;  ///< why a run is not finished or not readable

  CsvSummary eval;    ///< its last `keep` rows (read_run)
  bool goal = false;  ///< eval.csv has success rates
  CsvSummary train;   ///< its last row; empty header when missing or bad
  std::string train_problem;
};

/// Reads a run folder. Throws ConfigError when config.toml is missing,
/// unreadable or has no env/algorithm plugin; every other problem becomes
/// the run's state and detail. eval.csv is read for finished runs only
/// (its last `keep` rows kept), train.csv for runs with evaluations (its
/// last row kept); steps that repeat or go back in either make the run
/// Disordered.
Run read_run(const std::string &dir, std::size_t keep);

/// The rows of a shooting action log (instance,step,seed,a0,a1,reward).
struct ActionLog {
  std::string path;
  struct Row {
    double instance, step, a0, a1;
  };
  std::vector<Row> rows;
};

/// Finds the action log of a shooting run: `[env] action_log` (absolute, or
/// relative to the run folder, then to the current folder), else
/// `actions.csv` in the run folder. "" when there is none; `configured` gets
/// the configured name when it was set but not found.
std::string find_action_log(const Run &run, std::string &configured);

/// Reads an action log; throws CsvError.
ActionLog read_action_log(const std::string &path);

}  // namespace vmfer::host::report
