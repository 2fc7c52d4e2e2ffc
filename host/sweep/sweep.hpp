// `vmfer sweep`: a grid of runs on this machine's cores, or under mpirun.
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace vmfer::host {

struct SweepOptions {
  std::string file;      ///< the sweep TOML
  std::string out;       ///< the sweep folder (default from the file)
  unsigned jobs = 0;     ///< runs at a time (per rank under MPI); 0 = the
                         ///< number of cores (1 per rank under MPI)
  bool dry_run = false;  ///< print the runs only
  /// Writes the report of the finished runs (their folders) into a folder;
  /// returns its exit code. The sweep does not include the report command:
  /// main.cpp hands it `vmfer report` (unset: no report is written).
  std::function<int(const std::vector<std::string> &runs,
                    const std::string &out)>
      report;
};

/// Runs the sweep. Returns the exit code.
int sweep_command(const SweepOptions &options);

}  // namespace vmfer::host
