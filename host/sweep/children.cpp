// Child processes of `vmfer sweep`, their logs, signals.
#include <fcntl.h>
#include <sched.h>
#include <sys/prctl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <deque>
#include <fstream>
#include <thread>

#include "sweep/children.hpp"

namespace vmfer::host::sweep {

namespace {

volatile std::sig_atomic_t g_count = 0;
volatile std::sig_atomic_t g_last = 0;
extern "C" void on_sweep_signal(int sig) {
  g_count = g_count + 1;
  g_last = sig;
}
const int kSignals[3] = {SIGINT, SIGTERM, SIGHUP};

void write_all(int fd, const std::string &s) {
  std::size_t done = 0;
  while (done < s.size()) {
    const ssize_t n = ::write(fd, s.data() + done, s.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return;
    done += std::size_t(n);
  }
}

}  // namespace

std::string shell_word(const std::string &s) {
  const bool plain = !s.empty() && s.find_first_not_of(
                                       "abcdefghijklmnopqrstuvwxyzABCDEFGHIJ"
                                       "KLMNOPQRSTUVWXYZ0123456789._+-/=,:@") ==
                                       std::string::npos;
  if (plain) return s;
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string attempt_header(const Job &job, int rank) {
  char stamp[32];
  const std::time_t t = std::time(nullptr);
  std::strftime(stamp, sizeof stamp, "%Y-%m-%d %H:%M:%S", std::localtime(&t));
  char host[256] = "";
  gethostname(host, sizeof host - 1);
  std::string line = std::string("# vmfer sweep ") + stamp + " on " + host;
  if (rank >= 0) line += " (rank " + std::to_string(rank) + ")";
  line += ": vmfer";
  for (const std::string &a : job.args) line += " " + shell_word(a);
  return line + "\n";
}

bool is_attempt_header(const std::string &line) {
  return line.rfind("# vmfer sweep ", 0) == 0;
}

bool Children::start(const Job &job, int rank, std::string *error) {
  const int fd =
      ::open(job.log.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (fd < 0) {
    *error = job.log + ": " + std::strerror(errno);
    return false;
  }
  write_all(fd, attempt_header(job, rank));
  const int null_fd = ::open("/dev/null", O_RDONLY | O_CLOEXEC);

  // Everything the child needs is prepared before fork: between fork and
  // exec it calls only async-signal-safe functions.
  std::vector<std::string> words = {"vmfer"};
  words.insert(words.end(), job.args.begin(), job.args.end());
  std::vector<char *> argv;
  for (std::string &w : words) argv.push_back(w.data());
  argv.push_back(nullptr);
  const pid_t parent = getpid();

  const pid_t pid = fork();
  if (pid == 0) {
    setpgid(0, 0);
    prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (getppid() != parent) _exit(130);
    if (null_fd >= 0) dup2(null_fd, STDIN_FILENO);
    dup2(fd, STDOUT_FILENO);
    dup2(fd, STDERR_FILENO);
    execv("/proc/self/exe", argv.data());
    static const char msg[] = "vmfer sweep: cannot execute /proc/self/exe\n";
    ssize_t unused = ::write(STDERR_FILENO, msg, sizeof msg - 1);
    (void)unused;
    _exit(kSpawnFailed);
  }
  const int saved = errno;
  if (pid < 0) {
    *error = std::string("cannot start a process: ") + std::strerror(saved);
    write_all(fd, "vmfer sweep: " + *error + "\n");
  }
  ::close(fd);
  if (null_fd >= 0) ::close(null_fd);
  if (pid < 0) return false;
  setpgid(pid, pid);  // also here, so it holds before any signal is sent
  children_.push_back({pid, job.index, Clock::now()});
  return true;
}

std::vector<Outcome> Children::reap() {
  std::vector<Outcome> out;
  for (std::size_t i = 0; i < children_.size();) {
    int status = 0;
    const pid_t r = waitpid(children_[i].pid, &status, WNOHANG);
    if (r == children_[i].pid || (r < 0 && errno == ECHILD)) {
      Outcome o;
      o.index = children_[i].index;
      o.code = r < 0                 ? kSpawnFailed
               : WIFEXITED(status)   ? WEXITSTATUS(status)
               : WIFSIGNALED(status) ? 128 + WTERMSIG(status)
                                     : 1;
      o.seconds =
          std::chrono::duration<double>(Clock::now() - children_[i].start)
              .count();
      out.push_back(o);
      children_.erase(children_.begin() + long(i));
    } else {
      ++i;
    }
  }
  return out;
}

void Children::signal_all(int sig) {
  if (sig == 0) return;
  for (const Child &c : children_) kill(c.pid, sig);
}

uint64_t file_size(const std::string &path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0 ? uint64_t(st.st_size) : 0;
}

std::vector<std::string> log_tail(const std::string &path, uint64_t offset,
                                  std::size_t lines) {
  std::ifstream f(path, std::ios::binary);
  std::deque<std::string> tail;
  if (!f) return {};
  f.seekg(std::streamoff(offset));
  std::string line;
  while (std::getline(f, line)) {
    if (is_attempt_header(line)) continue;
    // A live progress line (\r) shows its last state.
    if (const std::size_t cr = line.rfind('\r'); cr != std::string::npos)
      line = line.substr(cr + 1);
    tail.push_back(line);
    if (tail.size() > lines) tail.pop_front();
  }
  return {tail.begin(), tail.end()};
}

SignalCounter::SignalCounter() {
  g_count = 0;
  g_last = 0;
  struct sigaction sa {};
  sa.sa_handler = on_sweep_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;  // no SA_RESTART: sleeps end early
  for (int i = 0; i < 3; ++i) sigaction(kSignals[i], &sa, &old_[i]);
}

SignalCounter::~SignalCounter() {
  for (int i = 0; i < 3; ++i) sigaction(kSignals[i], &old_[i], nullptr);
}

int SignalCounter::count() const { return g_count; }
int SignalCounter::last() const { return g_last; }

int signal_to_forward(int received) {
  if (received == SIGTERM && std::getenv("SLURM_JOB_ID")) return 0;
  return received == SIGHUP ? SIGTERM : received;
}

void nap(int ms) {
  timespec ts{ms / 1000, long(ms % 1000) * 1000000L};
  nanosleep(&ts, nullptr);
}

unsigned available_cpus() {
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof set, &set) == 0) {
    const int n = CPU_COUNT(&set);
    if (n > 0) return unsigned(n);
  }
  const unsigned h = std::thread::hardware_concurrency();
  return h ? h : 1;
}

}  // namespace vmfer::host::sweep
