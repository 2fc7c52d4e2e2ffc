// `vmfer sweep` across MPI ranks: whether a launcher started this process,
// and (built with VMFER_HAVE_MPI) the transport between rank 0, which
// schedules, and the other ranks, which run what it assigns them.
#pragma once

#include <vector>

#include "sweep/children.hpp"

namespace vmfer::host::sweep {

/// True when a launcher (mpirun, srun) started this process: Open MPI's
/// OMPI_COMM_WORLD_SIZE, PMIx's PMIX_RANK or PMI's PMI_RANK / PMI_SIZE.
bool under_launcher();
/// The world size and rank the launcher announced (-1 when not said).
int launcher_size();
int launcher_rank();

/// Rank 0's side of the MPI protocol (defined with VMFER_HAVE_MPI).
class Remote;

#ifdef VMFER_HAVE_MPI
/// A session: MPI_Init on construction, MPI_Finalize on destruction.
class MpiSession {
 public:
  MpiSession();
  ~MpiSession();
  MpiSession(const MpiSession &) = delete;
  MpiSession &operator=(const MpiSession &) = delete;
  int rank() const { return rank_; }
  int size() const { return size_; }

 private:
  int rank_ = 0, size_ = 1;
};

/// Rank 0 -> every other rank: start (code 0) or stop (the exit code).
void mpi_send_go(int code);
/// Every other rank: waits for rank 0's go (without spinning a core).
int mpi_wait_go();
/// Rank 0 -> every other rank, after the report: finalize now.
void mpi_send_done();
/// Ends every rank (MPI_Abort).
[[noreturn]] void mpi_abort(int code);

/// What rank 0 hears from the other ranks.
struct RemoteEvent {
  enum Kind { Result, Request, Bye } kind;
  int rank = 0;
  Outcome outcome;   ///< Result
  int requests = 0;  ///< Request: runs the rank asks for
};

class Remote {
 public:
  int workers() const;  ///< ranks other than 0
  std::vector<RemoteEvent> poll();
  void assign(int rank, const Job &job);
  void stop(int rank);             ///< no run for one request
  void signal(int rank, int sig);  ///< forward a signal to its children
};

/// The other ranks: ask rank 0 for runs, up to `jobs` at a time, until it
/// has none left or a signal arrives. Returns the rank's exit code.
int mpi_worker(unsigned jobs, int rank);
#endif

}  // namespace vmfer::host::sweep
