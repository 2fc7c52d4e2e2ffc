// The plan of a sweep: its runs as the sweep file gives them, each run's
// resolved configuration and what its folder already holds, the folders
// and logs, and the lock on the sweep folder. `--dry-run` prints it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <toml++/toml.h>

#include "sweep/file.hpp"
#include "sweep/run_folder.hpp"
#include "sweep/sweep.hpp"

namespace vmfer::host::sweep {

/// Holds an exclusive flock on <sweep folder>/sweep.lock while alive, so
/// two sweeps never run the same folder at once.
class FolderLock {
 public:
  explicit FolderLock(const std::string &path);
  ~FolderLock();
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

  std::string dir(std::size_t i) const;
  std::string dir_abs(std::size_t i) const;
  std::string log(std::size_t i) const;
  std::string log_abs(std::size_t i) const;
};

/// Reads, resolves and (unless dry) locks and classifies. Throws
/// ConfigError when a run does not resolve or a run folder holds another
/// run.
Plan make_plan(const SweepOptions &opt);

/// "3 new, 2 to resume", ...: the runs by what their folders hold.
std::string counts_text(const Plan &p);

/// `vmfer sweep --dry-run`: every run, its state, folder and overrides.
int print_dry_run(const Plan &p);

}  // namespace vmfer::host::sweep
