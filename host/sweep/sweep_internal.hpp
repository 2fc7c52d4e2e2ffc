// The parts of `vmfer sweep` (host/sweep.cpp), shared by its files:
//
//   sweep_file.cpp  the sweep file: axes, the crossed runs, their names and
//                   overrides; every run's configuration resolved up front;
//                   what an existing run folder holds
//   sweep_exec.cpp  child processes (`vmfer train`), their logs, signals
//   sweep_mpi.cpp   the MPI transport between rank 0 and the other ranks
//                   (built when CMake finds MPI: VMFER_HAVE_MPI)
//   sweep.cpp       the scheduler, the progress line, the summary, the report
#pragma once

#include <sys/types.h>

#include <chrono>
#include <csignal>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <toml++/toml.h>

namespace vmfer::host::sweep {

// ---------------------------------------------------------------- the file

/// One `--set table.key=value` of a run, with where the sweep file set it.
struct Override {
  std::string text;   ///< "table.key=value" as passed to `vmfer train --set`
  std::string where;  ///< "sweep.toml:12:3" (for messages)
};

/// One run of the grid: one value of every axis.
struct RunSpec {
  std::string name;            ///< folder name, unique in the sweep
  std::string base;            ///< absolute config path; "" = built-in default
  std::string base_shown;      ///< the config path as shown to the user
  std::vector<Override> sets;  ///< the sweep's `set`, then each axis's
  std::size_t common = 0;      ///< sets[0, common) are the sweep's `set`
};

struct SweepFile {
  std::string path;               ///< as given
  std::string out;                ///< `out` of the file ("" = not given)
  std::vector<std::string> axes;  ///< axis names, outermost first
  std::vector<RunSpec> runs;      ///< the cross product, in order
};

/// Reads and checks the sweep file. Throws ConfigError naming file, line,
/// column and key.
SweepFile read_sweep_file(const std::string &path);

/// The overrides the sweep gives every run, before (threads) and after
/// (progress) the sweep file's own.
std::vector<std::string> host_sets_before();
std::vector<std::string> host_sets_after();

/// Every `--set` of a run, host overrides included, in order.
std::vector<std::string> all_sets(const RunSpec &run);

/// Resolves every run's configuration in-process (load_document + resolve),
/// as `vmfer train` would. Returns the resolved configurations (to_toml())
/// or throws ConfigError listing the distinct errors with the sweep file's
/// positions.
std::vector<toml::table> validate_runs(const SweepFile &sweep);

// ------------------------------------------------------- a run's folder

/// status.toml of a run folder (written by the trainer).
struct Status {
  std::string state;  ///< running | interrupted | finished | failed
  int64_t step = 0, steps = 0;
  std::string message;
};
std::optional<Status> read_status(const std::string &run_dir);

/// What a run folder holds before the sweep starts.
enum class Prior {
  New,       ///< no folder, or an empty one
  Finished,  ///< done: skipped
  Resume,    ///< a checkpoint: `vmfer train --resume`
  Restart,   ///< no checkpoint: moved aside, started afresh
};
struct PriorState {
  Prior kind = Prior::New;
  int64_t step = 0;  ///< env steps already done (Resume)
  std::string note;  ///< e.g. the state found
};

/// Re-resolves a run folder's config.toml with today's plugins, so that a
/// value written in an older accepted form (say hidden = "256,256" for a
/// list parameter) compares equal to the same value in today's form.
/// Returns nullopt when the file no longer resolves.
using Normalizer =
    std::function<std::optional<toml::table>(const std::string &path)>;

/// Classifies run_dir for a run whose resolved configuration is `expected`.
/// When the folder's config.toml differs as written, it is compared again
/// after `normalize` (if given). Throws ConfigError when the folder holds a
/// run of another configuration or is not a folder.
PriorState classify(const std::string &run_dir, const toml::table &expected,
                    const Normalizer &normalize = {});

/// The first difference between two resolved configurations that matters
/// ("" when none): keys present on both sides, plugin_paths ignored, floats
/// compared to the precision config.toml is written with.
std::string config_difference(const toml::table &expected,
                              const toml::table &found);

/// Renames run_dir to run_dir.failed-<n> (first free n); returns the name.
std::string move_aside(const std::string &run_dir);

// ------------------------------------------------------ child processes

/// One run to start: the arguments after argv[0] of `vmfer train`.
struct Job {
  std::size_t index = 0;
  std::string name;
  std::string log;                ///< stdout and stderr, appended
  std::vector<std::string> args;  ///< e.g. {"train", "--resume", DIR}
};

/// How a child ended. code: its exit code, 128 + signal when killed,
/// kNotStarted when a rank handed the job back unstarted.
struct Outcome {
  std::size_t index = 0;
  int code = 0;
  double seconds = 0;
};
inline constexpr int kNotStarted = -1;
inline constexpr int kSpawnFailed = 127;

using Clock = std::chrono::steady_clock;

/// The children of this process, each `vmfer train` (/proc/self/exe) in its
/// own process group (a terminal's Ctrl-C reaches only the sweep, which
/// forwards it), with SIGTERM when this process dies, stdin from /dev/null
/// and stdout and stderr appended to the job's log.
class Children {
 public:
  struct Child {
    pid_t pid;
    std::size_t index;
    Clock::time_point start;
  };
  /// Writes the attempt's header line to the log and starts the child.
  /// Returns false (and the reason) when it could not be started.
  bool start(const Job &job, int rank, std::string *error);
  /// The children that ended since the last call (waitpid WNOHANG).
  std::vector<Outcome> reap();
  void signal_all(int sig);
  std::size_t size() const { return children_.size(); }
  const std::vector<Child> &children() const { return children_; }

 private:
  std::vector<Child> children_;
};

/// The header line of one attempt in a run's log (rank < 0: no MPI).
std::string attempt_header(const Job &job, int rank);
/// True for the header lines attempt_header writes.
bool is_attempt_header(const std::string &line);

/// The last `lines` lines of path after byte `offset` (attempt headers
/// left out).
std::vector<std::string> log_tail(const std::string &path, uint64_t offset,
                                  std::size_t lines);
uint64_t file_size(const std::string &path);

/// SIGINT, SIGTERM and SIGHUP counted while alive (previous handlers
/// restored after). No SA_RESTART: a sleep returns early on a signal.
class SignalCounter {
 public:
  SignalCounter();
  ~SignalCounter();
  SignalCounter(const SignalCounter &) = delete;
  SignalCounter &operator=(const SignalCounter &) = delete;
  int count() const;
  int last() const;  ///< the last signal received

 private:
  struct sigaction old_[3];
};

/// The signal to pass on to the runs for one the sweep received (0: none).
/// SIGHUP becomes SIGTERM. Inside a Slurm job (SLURM_JOB_ID) SIGTERM is
/// not passed on: Slurm (scancel, the time limit) sends it to every process
/// of the job's steps, the runs included, and a second signal makes a run
/// stop at once, without its checkpoint.
int signal_to_forward(int received);

/// Sleeps up to ms milliseconds (less when a signal arrives).
void nap(int ms);

/// CPUs this process may run on (sched_getaffinity).
unsigned available_cpus();

// ----------------------------------------------------------------- MPI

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
