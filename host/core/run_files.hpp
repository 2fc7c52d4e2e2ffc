// The files of a run folder (docs/configuration.md, docs/experiments.md):
//
//   config.toml       the resolved configuration, written once
//   train.csv         a row per log interval; columns grow as metrics appear
//   eval.csv          a row per evaluation
//   log.txt           every message of the run (instances.hpp, Log)
//   status.toml       running | interrupted | finished | failed, and the step
//   checkpoint.vmfer  the whole run (checkpoint.hpp)
//   .lock             the pid of the process that owns the folder (RunLock)
//
// The CSV tables keep their rows in memory, so that a checkpoint holds them
// and a resumed run rewrites each file as it was at the checkpoint, however
// far the killed process had written past it.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "core/checkpoint.hpp"
#include "core/config.hpp"

namespace vmfer::host {

inline constexpr const char *kStatusFile = "status.toml";
inline constexpr const char *kLockFile = ".lock";

/// Owns a run folder for as long as it lives: an exclusive flock on
/// RUN_DIR/.lock, which holds the owner's pid. train, resume and render take
/// it before they write anything, so that two processes never write one
/// folder. The lock vanishes with its process (kill -9 included); a .lock
/// left behind only holds a stale pid and is taken over. Taking the lock
/// removes the checkpoint temporaries of earlier, dead writers.
class RunLock {
 public:
  /// Throws RunError naming the holder's pid when another process owns the
  /// folder, or when the lock file cannot be made, unless `writable_only`:
  /// then a folder this process cannot write (EACCES, EROFS) is read
  /// without a lock, as nothing here can change it.
  explicit RunLock(const std::string &run_dir, bool writable_only = false);
  ~RunLock();
  RunLock(const RunLock &) = delete;
  RunLock &operator=(const RunLock &) = delete;
  /// The pid a stale .lock named when it was taken over (0: none).
  long stale_pid() const { return stale_pid_; }

 private:
  std::string path_;
  int fd_ = -1;
  long stale_pid_ = 0;
};

/// A CSV file whose rows are kept as text. A new column rewrites the file
/// (atomically); other rows are appended.
class CsvTable {
 public:
  /// fixed: columns known up front (the header is written at once);
  /// otherwise the header is written with the first row.
  CsvTable(std::string path, std::vector<std::string> fixed = {});
  /// Adds a row of (column, formatted value); missing columns stay empty.
  void add(const std::vector<std::pair<std::string, std::string>> &row);
  std::size_t rows() const { return rows_.size(); }

  void save(StateOut &out) const;
  /// Restores the rows of a checkpoint and rewrites the file with them.
  void load(StateIn &in);
  /// Writes the whole file (temporary file, then rename).
  void rewrite() const;

 private:
  std::string line(const std::vector<std::string> &cells) const;
  void append(const std::vector<std::string> &cells) const;
  std::string path_;
  std::vector<std::string> columns_;
  std::vector<std::vector<std::string>> rows_;  // one cell per column
};

/// Writes status.toml atomically: state is running, interrupted, finished or
/// failed; message (may be empty) says why a run failed.
void write_status(const std::string &run_dir, const std::string &state,
                  uint64_t step, uint64_t steps, const std::string &message);

/// The resolved configuration as written to config.toml (and checkpoints).
std::string config_text(const Config &config);

/// "%.10g" and friends.
std::string format_number(const char *format, double x);

}  // namespace vmfer::host
