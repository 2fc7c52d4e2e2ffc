// Helpers of the `vmfer sweep` tests: tiny sweeps on the pendulum, run
// folders read back, a sweep started in the background.
#pragma once

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "../../support/process.hpp"

namespace vmfer::test::sweep {

namespace fs = std::filesystem;

inline const std::string kExe = VMFER_EXE;
inline const std::string kTestPlugins = VMFER_TEST_PLUGIN_DIR;

/// `set` of a run of a few hundred steps: about a second on a busy core.
inline std::string tiny_set(int steps) {
  return "set = [\"run.steps=" + std::to_string(steps) +
         "\", \"run.warmup_steps=100\", \"run.batch_size=16\", "
         "\"run.eval_every=0\", \"run.eval_episodes=1\", "
         "\"run.log_every=100\"]\n";
}

inline std::string write(const std::string &path, const std::string &text) {
  std::ofstream(path) << text;
  return path;
}

/// The environment of every vmfer the tests start: the test plugins too.
inline std::string env() {
  return "VMFER_PLUGIN_PATH=" + sh(kTestPlugins) + " ";
}

inline Result run_vmfer(const std::string &args) {
  return run(env() + sh(kExe) + " " + args);
}

/// The first cell of every row of a CSV file (the step column).
inline std::vector<long> steps_of(const std::string &csv) {
  std::ifstream f(csv);
  std::string line;
  std::vector<long> out;
  std::getline(f, line);  // header
  while (std::getline(f, line))
    if (!line.empty()) out.push_back(std::stol(line.substr(0, line.find(','))));
  return out;
}

/// The state in a run folder's status.toml ("" when there is none).
inline std::string state_of(const std::string &run_dir) {
  std::ifstream f(run_dir + "/status.toml");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind("state = ", 0) == 0) {
      const std::size_t a = line.find_first_of("'\""),
                        b = line.find_last_of("'\"");
      return a < b ? line.substr(a + 1, b - a - 1) : "";
    }
  return "";
}

/// The attempt header lines ("# vmfer sweep ...") of a run's log.
inline std::vector<std::string> attempts(const std::string &log) {
  std::ifstream f(log);
  std::string line;
  std::vector<std::string> out;
  while (std::getline(f, line))
    if (line.rfind("# vmfer sweep ", 0) == 0) out.push_back(line);
  return out;
}

/// A command started through /bin/sh in the background (exec'ed through
/// env, so the pid is the program's and the command may begin with
/// VAR=value), stdout and stderr to files.
struct Background {
  pid_t pid = -1;
  std::string out, err;
  Background(const std::string &command, const std::string &dir)
      : out(dir + "/bg.out"), err(dir + "/bg.err") {
    const std::string full = "exec env " + command + " >" + sh(out) + " 2>" +
                             sh(err) + " </dev/null";
    pid = fork();
    if (pid == 0) {
      execl("/bin/sh", "sh", "-c", full.c_str(), static_cast<char *>(nullptr));
      _exit(127);
    }
  }
  /// Waits for the exit code (128 + signal when killed).
  int wait() {
    int status = 0;
    waitpid(pid, &status, 0);
    pid = -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  }
  ~Background() {
    if (pid > 0) {
      kill(pid, SIGKILL);
      waitpid(pid, nullptr, 0);
    }
  }
};

/// Polls until `ready` holds or `seconds` pass; returns whether it held.
inline bool eventually(const std::function<bool()> &ready, double seconds) {
  const auto end =
      std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end) {
    if (ready()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return ready();
}

}  // namespace vmfer::test::sweep
