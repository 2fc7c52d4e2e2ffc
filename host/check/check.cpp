// The check room: `vmfer check`, the ABI conformance suite for plugin
// authors.
//
// What it owns. This file runs each library's checks in a child process
// and turns the child's report into results: check_libraries() and
// check_command() (check.hpp). The rest of the room, by plugin kind and
// check family:
//
//   output.*         the results: text lines as they come, or one JSON
//                    document (--json)
//   child.*          the check process: load the library, run its plugins'
//                    checks by kind
//   suite.*          the Suite that names and reports each check, Skip,
//                    EXPECT, the seeded draws of bad calls, small helpers
//   memory.cpp       repeated create and destroy (every kind)
//   host_runner.*    runs the vmfer executable itself as a child
//   training.*       the short `vmfer train` run (every kind)
//   env*             environments: the basic contract (env.cpp), the render
//                    extension, the bad calls
//   algorithm*       algorithms: the basic contract (algorithm.cpp), the
//                    critic values and action gradients, the feedback
//                    extension, the bad calls
//   sampler*         samplers: the basic contract (sampler.cpp), the
//                    feedback it declares and consumes over varied rounds,
//                    the bad calls
//
// A new check is a small named function in the file of its kind and
// family, called in order from check_env(), check_algorithm() or
// check_sampler(); its name is what `vmfer check` prints. Names and their
// order are part of the output that tools read: add, never rename.
//
// What it may include: the core (`#include "core/..."`) and its own files
// (`#include "check/..."`), nothing of another command; the build gives
// this part a view of only those two folders (host/CMakeLists.txt).
#include "check/check.hpp"

#include <fcntl.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>

#include "check/child.hpp"
#include "check/output.hpp"
#include "core/errors.hpp"
#include "core/loader.hpp"

namespace vmfer::host {

namespace {

namespace fs = std::filesystem;
using check::Output;

/// Warns about ids of the checked library that an installed plugin (the
/// built-in folder, VMFER_PLUGIN_PATH) already offers: with both on the
/// search path the host loads the first one it finds and not the other.
void warn_collisions(
    const std::string &library,
    const std::vector<std::pair<std::string, std::string>> &ids,
    std::unique_ptr<PluginSet> &installed, Output &out) {
  if (ids.empty()) return;
  if (!installed) {
    installed = std::make_unique<PluginSet>();
    installed->discover({});
  }
  std::error_code ec;
  const fs::path self = fs::weakly_canonical(library, ec);
  for (const auto &[kind, id] : ids)
    for (const Plugin &p : installed->plugins()) {
      if (kind_name(p.kind) != kind || p.id != id) continue;
      const fs::path other = fs::weakly_canonical(p.library->path, ec);
      if (other == self) continue;
      out.warning(kind + " '" + id + "' is also offered by " + p.library->path +
                  ": with both on the search path the host loads the first "
                  "it finds and not the other");
    }
}

/// Forks the check process of one library, its report on the write end of
/// fds; the parent's pid of the child.
pid_t start_check_process(const std::string &lib, int fds[2], unsigned timeout,
                          bool json) {
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid != 0) return pid;
  close(fds[0]);
  // A checker that is itself killed (even by SIGKILL) takes its check
  // process with it: no plugin code is left running without a parent.
  prctl(PR_SET_PDEATHSIG, SIGKILL);
  if (getppid() != parent) _exit(1);  // the parent died before prctl
  // A crash of the plugin kills the child with its signal, for the
  // parent to report (also when a sanitizer runtime installed handlers).
  for (int sig : {SIGSEGV, SIGBUS, SIGFPE, SIGILL}) std::signal(sig, SIG_DFL);
  // The child's stdout is the parent's: keep plugin output off a JSON
  // document.
  if (json) {
    const int null = open("/dev/null", O_WRONLY);
    if (null >= 0) dup2(null, STDOUT_FILENO);
  }
  alarm(timeout);
  _exit(check::child_main(lib, fds[1]));
}

/// What the parent reads from the check process (check/suite.hpp).
struct Report {
  std::string running, call;  // the check, and the plugin call it made
  std::vector<std::pair<std::string, std::string>> ids;  // kind, id
};

/// Reads the check process's lines until it closes the pipe, passing each
/// result to out.
Report read_report(std::FILE *in, Output &out) {
  Report r;
  char line[8192];
  while (std::fgets(line, sizeof line, in)) {
    std::string l(line);
    if (!l.empty() && l.back() == '\n') l.pop_back();
    if (l.rfind("I ", 0) == 0) {
      const std::size_t space = l.find(' ', 2);
      if (space != std::string::npos)
        r.ids.emplace_back(l.substr(2, space - 2), l.substr(space + 1));
    } else if (l.rfind("B ", 0) == 0) {
      r.running = l.substr(2);
      r.call.clear();
    } else if (l.rfind("C ", 0) == 0) {
      r.call = l.substr(2);
    } else if (l == "P") {
      out.check("ok", r.running, "");
      r.running.clear();
    } else if (l.rfind("S ", 0) == 0) {
      out.check("skip", r.running, l.substr(2));
      r.running.clear();
    } else if (l.rfind("F ", 0) == 0) {
      out.check("fail", r.running, l.substr(2));
      r.running.clear();
    }
  }
  return r;
}

/// Fails the check that was running when the process died or exited, with
/// the signal or code and the plugin call it was in.
void report_end(const Report &r, int status, Output &out) {
  const std::string in_call =
      r.running.empty() || r.call.empty() ? "" : " in " + r.call;
  if (WIFSIGNALED(status)) {
    const int sig = WTERMSIG(status);
    out.check("fail", r.running.empty() ? "(between checks)" : r.running,
              "the check process died of signal " + std::to_string(sig) + " (" +
                  (sig == SIGALRM ? "time limit" : strsignal(sig)) + ")" +
                  (sig == SIGALRM ? "" : ": the plugin crashed") + in_call);
  } else if (!r.running.empty()) {
    out.check("fail", r.running,
              "the check process exited (code " +
                  std::to_string(WEXITSTATUS(status)) + ") during the check" +
                  in_call);
  }
}

/// Folders stand for the *.so files in them (sorted).
std::vector<std::string> expand_libraries(const std::vector<std::string> &in) {
  std::vector<std::string> out;
  for (const auto &p : in) {
    std::error_code ec;
    if (!std::filesystem::is_directory(p, ec)) {
      out.push_back(p);
      continue;
    }
    std::vector<std::string> files;
    for (const auto &e : std::filesystem::directory_iterator(p, ec))
      if (e.path().extension() == ".so") files.push_back(e.path().string());
    std::sort(files.begin(), files.end());
    out.insert(out.end(), files.begin(), files.end());
  }
  return out;
}

}  // namespace

int check_libraries(const std::vector<std::string> &libraries, unsigned timeout,
                    bool json) {
  Output out(json);
  std::unique_ptr<PluginSet> installed;  // discovered on first need
  for (const std::string &lib : libraries) {
    out.library(lib);
    int fds[2];
    if (pipe(fds) != 0) throw RunError("check: pipe failed");
    const pid_t pid = start_check_process(lib, fds, timeout, json);
    if (pid < 0) throw RunError("check: fork failed");
    close(fds[1]);
    std::FILE *in = fdopen(fds[0], "r");
    const Report r = read_report(in, out);
    std::fclose(in);
    int status = 0;
    waitpid(pid, &status, 0);
    report_end(r, status, out);
    warn_collisions(lib, r.ids, installed, out);
  }
  return out.finish();
}

int check_command(const std::vector<std::string> &libraries_or_folders,
                  unsigned timeout_seconds, bool json) {
  return check_libraries(expand_libraries(libraries_or_folders),
                         timeout_seconds, json);
}

}  // namespace vmfer::host
