// The scheduler of a sweep: hands out the runs of a plan one at a time, to
// this process's children (the local pool, `jobs` at a time) and, under
// MPI, to the other ranks as they ask for work; passes signals on to the
// runs; records how each run ended on the Board.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "sweep/children.hpp"
#include "sweep/mpi.hpp"
#include "sweep/plan.hpp"
#include "sweep/progress.hpp"

namespace vmfer::host::sweep {

class Coordinator {
 public:
  /// remote: the other ranks (rank 0 under MPI), else null; rank: -1
  /// without MPI.
  Coordinator(Plan &plan, unsigned jobs, Remote *remote, int rank);

  /// Runs the sweep to its end; returns the exit code (progress.hpp's
  /// finish()).
  int run();

 private:
  // Set-up: skipped runs, folders moved aside, the queue.
  void prepare();
  /// `vmfer train` of run i: a new run, or --resume of its folder.
  Job job(std::size_t i) const;

  // The loop: reap, hear the ranks, start runs, until nothing is left.
  void loop(const SignalCounter &signals);
  std::size_t pop();
  void start(std::size_t i, int rank);
  void ended(const Outcome &o);
  void on_signal(int sig);
  std::size_t running() const;
  std::string on(int rank) const;

  // The other ranks (no-ops without MPI).
  void hear_ranks();
  void serve_ranks();
  void release_ranks();
  void signal_ranks(int sig);
  bool ranks_gone() const;

  Plan &plan_;
  unsigned jobs_;
  int rank_;  ///< -1 without MPI
  Board board_;
  Children children_;
  int remote_running_ = 0;
#ifdef VMFER_HAVE_MPI
  Remote *remote_ = nullptr;
  std::vector<int> requests_;  ///< runs each rank asked for, not yet given
  std::vector<bool> bye_;      ///< ranks that have nothing left to do
#endif
  bool interrupted_ = false, killed_ = false;
  Clock::time_point begin_;
  Progress progress_;
};

}  // namespace vmfer::host::sweep
