// sweep/: `vmfer sweep`, a grid of runs on this machine's cores, or under
// mpirun/srun on every rank's.
//
// What it owns, by file:
//   sweep.hpp/.cpp       the command: local or MPI, plan, dry run or run
//   file.hpp/.cpp        the sweep file: axes, the crossed runs, their
//                        names and overrides; every run resolved up front
//   run_folder.hpp/.cpp  what a run folder holds before the sweep (finished,
//                        resume, restart) and whether it is the same run
//   plan.hpp/.cpp        the plan: runs, configurations, prior states,
//                        folders and logs, the folder lock; --dry-run
//   scheduler.hpp/.cpp   the Coordinator: the queue, the local pool and the
//                        other ranks, signals, how each run ended
//   children.hpp/.cpp    child processes (`vmfer train`), their logs, the
//                        sweep's own signals
//   progress.hpp/.cpp    the status line and its ETA
//   summary.cpp          the summary at the end, the report of the runs
//   mpi.hpp, mpi.cpp     the MPI transport between rank 0 and the others
//                        (mpi.cpp built with VMFER_HAVE_MPI); launcher.cpp
//                        tells whether mpirun/srun started this process
//
// It may include core/ and itself only (the build gives it no other part of
// host/). It never includes report/: the report at the end of a sweep is
// handed in through SweepOptions::report by main.cpp.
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
