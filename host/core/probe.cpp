// The probe of the loader (loader.hpp): a library outside the built-in
// folder is first loaded in a child process, `vmfer __probe-library PATH...`,
// which reports on its stdout what it loads ("lib i", "stage ...",
// "refused ...", "id kind id", "done"). A library in which the child
// crashes or hangs is refused, named with the stage it was in, without any
// of its code having run in this process.
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "core/loader.hpp"

namespace fs = std::filesystem;

namespace vmfer::host {

namespace {
/// Seconds a library may take to load in its probe process:
/// VMFER_LOAD_TIMEOUT, default 20.
int probe_seconds() {
  const char *v = std::getenv("VMFER_LOAD_TIMEOUT");
  const int s = v ? std::atoi(v) : 0;
  return s > 0 ? s : 20;
}
}  // namespace

int PluginSet::probe_main(const std::vector<std::string> &paths) {
  for (std::size_t i = 0; i < paths.size(); ++i) {
    std::printf("lib %zu\n", i);
    std::fflush(stdout);
    // One set per library, never destroyed: each library is judged alone,
    // as it would be loaded first, and nothing is unloaded.
    auto *set = new PluginSet;
    set->probing_ = true;
    set->load_file(paths[i]);
    for (const auto &r : set->refusals_) {
      const std::string line = r.substr(r.find(": ") + 2);
      std::printf("refused %s\n", line.c_str());
    }
    for (const auto &p : set->plugins_)
      std::printf("id %s %s\n", kind_name(p.kind), p.id.c_str());
    std::printf("done\n");
    std::fflush(stdout);
  }
  std::_Exit(0);  // no deinit, no destructors: the process is thrown away
}

bool PluginSet::needs_probe(const std::string &path) const {
  if (probing_ || !probe_others_) return false;
  std::error_code ec;
  const std::string builtin = builtin_dir();
  return builtin.empty() ||
         fs::weakly_canonical(fs::path(path).parent_path(), ec) !=
             fs::weakly_canonical(builtin, ec);
}

namespace {

/// What one probe child reported: the finished libraries in order, and how
/// the child ended while it loaded the next one ("" when it finished all).
struct ChildReport {
  std::vector<PluginSet::Probed> finished;
  std::string failure;
};

/// Starts `vmfer __probe-library PATH...` with its stdout on a pipe, its
/// stderr on /dev/null. Returns the child's pid and sets *read_fd, or -1
/// when no child could be made.
pid_t start_probe_child(const std::vector<std::string> &paths, int *read_fd) {
  int fds[2];
  if (pipe(fds) != 0) return -1;
  const pid_t pid = fork();
  if (pid < 0) {
    close(fds[0]);
    close(fds[1]);
    return -1;
  }
  if (pid == 0) {
    dup2(fds[1], STDOUT_FILENO);
    close(fds[0]);
    close(fds[1]);
    const int null = open("/dev/null", O_WRONLY);
    if (null >= 0) dup2(null, STDERR_FILENO);
    // Under AddressSanitizer, let a crash end the probe by its signal.
    const char *asan = std::getenv("ASAN_OPTIONS");
    const std::string opts =
        std::string(asan ? asan : "") +
        ":handle_segv=0:handle_sigbus=0:handle_sigfpe=0:handle_sigill=0";
    setenv("ASAN_OPTIONS", opts.c_str(), 1);
    const std::string exe = fs::read_symlink("/proc/self/exe").string();
    std::vector<char *> argv{const_cast<char *>(exe.c_str()),
                             const_cast<char *>("__probe-library")};
    for (const auto &p : paths) argv.push_back(const_cast<char *>(p.c_str()));
    argv.push_back(nullptr);
    execv(exe.c_str(), argv.data());
    _exit(127);
  }
  close(fds[1]);
  *read_fd = fds[0];
  return pid;
}

/// Reads a probe child's report lines from fd until it closes or a library
/// takes longer than `seconds` (each library has them from the moment the
/// child starts it). Fills report->finished; returns whether it hung, and
/// the stage the child reported last in *last_stage.
bool read_probe_report(int fd, int seconds, ChildReport *report,
                       std::string *last_stage) {
  using clock = std::chrono::steady_clock;
  auto deadline = clock::now() + std::chrono::seconds(seconds);
  std::string pending;
  *last_stage = "dlopen";
  PluginSet::Probed current;
  const auto take = [&](const std::string &line) {
    if (line.rfind("lib ", 0) == 0) {
      current = {};
      *last_stage = "dlopen";
      deadline = clock::now() + std::chrono::seconds(seconds);
    } else if (line.rfind("stage ", 0) == 0) {
      *last_stage = line.substr(6);
    } else if (line.rfind("refused ", 0) == 0) {
      if (current.why.empty()) current.why = line.substr(8);
    } else if (line.rfind("id ", 0) == 0) {
      current.ids.push_back(line.substr(3));  // "kind id"
    } else if (line == "done") {
      report->finished.push_back(current);
    }
  };
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
                          deadline - clock::now())
                          .count();
    if (left <= 0) return true;
    pollfd p{fd, POLLIN, 0};
    if (poll(&p, 1, int(std::min<long long>(left, 1000))) <= 0) continue;
    char buf[4096];
    const ssize_t n = read(fd, buf, sizeof buf);
    if (n <= 0) return false;
    pending.append(buf, std::size_t(n));
    for (std::size_t nl; (nl = pending.find('\n')) != std::string::npos;) {
      take(pending.substr(0, nl));
      pending.erase(0, nl + 1);
    }
  }
}

/// Why a probe child ended before it finished every library.
std::string probe_failure(bool hung, int status, int seconds,
                          const std::string &last_stage) {
  const std::string where = " in " + last_stage +
                            " (probed in a child "
                            "process; not loaded)";
  if (hung) return "hung for " + std::to_string(seconds) + " s" + where;
  if (WIFSIGNALED(status))
    return std::string("crashed with signal ") +
           std::to_string(WTERMSIG(status)) + " (" +
           strsignal(WTERMSIG(status)) + ")" + where;
  return "exited" + where;
}

ChildReport run_probe_child(const std::vector<std::string> &paths,
                            int seconds) {
  ChildReport report;
  int fd = -1;
  const pid_t pid = start_probe_child(paths, &fd);
  if (pid < 0) {  // cannot probe: load as before
    report.finished.resize(paths.size());
    return report;
  }
  std::string last_stage;
  const bool hung = read_probe_report(fd, seconds, &report, &last_stage);
  close(fd);
  if (hung) kill(pid, SIGKILL);
  int status = 0;
  waitpid(pid, &status, 0);
  if (report.finished.size() < paths.size())
    report.failure = probe_failure(hung, status, seconds, last_stage);
  return report;
}

}  // namespace

void PluginSet::probe_all(const std::vector<std::string> &paths) {
  std::vector<std::string> todo;
  for (const auto &p : paths)
    if (!probed_.count(p) &&
        std::find(todo.begin(), todo.end(), p) == todo.end())
      todo.push_back(p);
  std::size_t next = 0;
  while (next < todo.size()) {
    const std::vector<std::string> rest(todo.begin() + long(next), todo.end());
    ChildReport r = run_probe_child(rest, probe_seconds());
    for (std::size_t k = 0; k < r.finished.size(); ++k)
      probed_[rest[k]] = std::move(r.finished[k]);
    next += r.finished.size();
    if (r.failure.empty()) continue;
    // The child ended in this library. When others were loaded before it
    // in the same process, it is judged again alone, so that a library is
    // never blamed for what an earlier one did.
    const std::string &failed = rest[r.finished.size()];
    if (!r.finished.empty()) {
      ChildReport alone = run_probe_child({failed}, probe_seconds());
      probed_[failed] = alone.failure.empty() && !alone.finished.empty()
                            ? std::move(alone.finished[0])
                            : Probed{alone.failure, {}};
    } else {
      probed_[failed] = Probed{r.failure, {}};
    }
    ++next;
  }
}

std::string PluginSet::probe(const std::string &path) {
  probe_all({path});
  const Probed &p = probed_.at(path);
  if (!p.why.empty()) return p.why;
  for (const auto &kind_id : p.ids) {
    const std::string id = kind_id.substr(kind_id.find(' ') + 1);
    for (const auto &q : plugins_)
      if (q.id == id)
        return kind_id.substr(0, kind_id.find(' ')) + " '" + id +
               "' is also offered by " + q.library->path +
               ", which comes first (ids must be unique); not loaded";
  }
  return "";
}

}  // namespace vmfer::host
