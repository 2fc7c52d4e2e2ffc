// The local pool's processes: each run a `vmfer train` child with its log,
// and the signals of the sweep itself.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <csignal>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace vmfer::host::sweep {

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

/// An argument as a shell would need it.
std::string shell_word(const std::string &s);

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

}  // namespace vmfer::host::sweep
