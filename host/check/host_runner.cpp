#include "check/host_runner.hpp"

#include <fcntl.h>
#include <sys/prctl.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace vmfer::host::check {

namespace fs = std::filesystem;

TempFolder::TempFolder() {
  const char *tmp = std::getenv("TMPDIR");
  std::string pattern =
      std::string(tmp && tmp[0] ? tmp : "/tmp") + "/vmfer-check-XXXXXX";
  if (!mkdtemp(pattern.data()))
    throw std::runtime_error("cannot create a folder in " + pattern);
  path_ = pattern;
}

TempFolder::~TempFolder() {
  std::error_code ec;
  fs::remove_all(path_, ec);
}

namespace {

std::string slurp(const std::string &path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// The environment of a host run: this one's, with VMFER_PLUGIN_PATH set to
/// the library alone.
std::vector<std::string> run_environment(const std::string &library) {
  std::vector<std::string> env;
  for (char **e = environ; e && *e; ++e)
    if (std::strncmp(*e, "VMFER_PLUGIN_PATH=", 18) != 0) env.emplace_back(*e);
  env.push_back("VMFER_PLUGIN_PATH=" + library);
  return env;
}

/// Forks and executes exe with argv and envp, its standard output and error
/// into the files out and errs, its input from /dev/null.
pid_t spawn(const std::string &exe, std::vector<char *> &argv,
            std::vector<char *> &envp, int out, int errs) {
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid != 0) return pid;
  // Dies with the check process; only the standard streams go along.
  prctl(PR_SET_PDEATHSIG, SIGKILL);
  if (getppid() != parent) _exit(127);
  const int in = open("/dev/null", O_RDONLY);
  if (in >= 0) dup2(in, STDIN_FILENO);
  dup2(out, STDOUT_FILENO);
  dup2(errs, STDERR_FILENO);
#ifdef SYS_close_range
  if (syscall(SYS_close_range, 3u, ~0u, 0u) != 0)
#endif
    for (int fd = 3; fd < 4096; ++fd) close(fd);
  execve(exe.c_str(), argv.data(), envp.data());
  _exit(127);
}

/// Waits for pid, killing it after seconds; the exit code or signal.
HostRunner::Result wait_for(pid_t pid, double seconds) {
  HostRunner::Result r;
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  int status = 0;
  for (;;) {
    const pid_t done = waitpid(pid, &status, WNOHANG);
    if (done == pid) break;
    if (done < 0 && errno != EINTR) break;
    if (std::chrono::steady_clock::now() > deadline) {
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      r.timed_out = true;
      break;
    }
    usleep(5000);
  }
  if (WIFEXITED(status)) r.code = WEXITSTATUS(status);
  if (WIFSIGNALED(status)) r.signal = WTERMSIG(status);
  return r;
}

}  // namespace

std::string tail(const std::string &text, std::size_t lines) {
  std::vector<std::string> kept;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);)
    if (!l.empty()) kept.push_back(l);
  std::string out;
  for (std::size_t i = kept.size() > lines ? kept.size() - lines : 0;
       i < kept.size(); ++i)
    out += (out.empty() ? "" : " | ") + kept[i];
  if (out.size() > 600) out = "..." + out.substr(out.size() - 600);
  return out.empty() ? "(no output)" : out;
}

HostRunner::HostRunner(const std::string &library) {
  std::error_code ec;
  library_ = fs::weakly_canonical(fs::absolute(library), ec).string();
}

HostRunner::Result HostRunner::run(const std::vector<std::string> &args,
                                   const std::string &dir,
                                   double seconds) const {
  std::error_code ec;
  const std::string exe = fs::read_symlink("/proc/self/exe", ec).string();
  if (ec) throw std::runtime_error("cannot find the vmfer executable");
  std::vector<std::string> env = run_environment(library_);
  std::vector<char *> argv{const_cast<char *>(exe.c_str())}, envp;
  for (const std::string &a : args)
    argv.push_back(const_cast<char *>(a.c_str()));
  argv.push_back(nullptr);
  for (std::string &e : env) envp.push_back(e.data());
  envp.push_back(nullptr);
  const std::string out_path = dir + "/stdout", err_path = dir + "/stderr";
  const int out =
      open(out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
  const int errs =
      open(err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
  if (out < 0 || errs < 0) {
    if (out >= 0) close(out);
    if (errs >= 0) close(errs);
    throw std::runtime_error("cannot create files in " + dir);
  }
  const pid_t pid = spawn(exe, argv, envp, out, errs);
  close(out);
  close(errs);
  if (pid < 0) throw std::runtime_error("fork failed");
  Result r = wait_for(pid, seconds);
  r.out = slurp(out_path);
  r.err = slurp(err_path);
  return r;
}

const std::map<std::string, std::string> &HostRunner::plugins() {
  if (listed_) return plugins_;
  TempFolder tmp;
  const Result r = run({"plugins"}, tmp.path(), 60);
  if (r.timed_out || r.code != 0)
    throw std::runtime_error("vmfer plugins failed: " + tail(r.err));
  std::istringstream lines(r.out);
  for (std::string line; std::getline(lines, line);) {
    std::istringstream fields(line);
    std::string kind, id, version, path;
    if (!(fields >> kind >> id >> version)) continue;
    std::getline(fields >> std::ws, path);
    plugins_[kind + " " + id] = path;
  }
  const std::string mine = "vmfer: refused " + library_ + ": ";
  std::istringstream errs(r.err);
  for (std::string line; std::getline(errs, line);)
    if (line.rfind(mine, 0) == 0) refusal_ = line.substr(mine.size());
  listed_ = true;
  return plugins_;
}

}  // namespace vmfer::host::check
