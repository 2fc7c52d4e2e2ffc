// check/host_runner.hpp -- runs the host program itself as a child, with
// the library under check on its search path (for the short training runs):
// TempFolder, HostRunner.
#pragma once

#include <map>
#include <string>
#include <vector>

namespace vmfer::host::check {

/// A temporary folder, removed with everything in it.
class TempFolder {
 public:
  TempFolder();
  ~TempFolder();
  TempFolder(const TempFolder &) = delete;
  TempFolder &operator=(const TempFolder &) = delete;
  const std::string &path() const { return path_; }

 private:
  std::string path_;
};

/// The last lines of a program's output, for a message.
std::string tail(const std::string &text, std::size_t lines = 3);

/// Runs this executable (the host) as a child with the library under check
/// alone on VMFER_PLUGIN_PATH, beside the built-in plugins.
class HostRunner {
 public:
  explicit HostRunner(const std::string &library);
  const std::string &library() const { return library_; }

  struct Result {
    int code = -1;   ///< exit code, when it exited
    int signal = 0;  ///< the signal that killed it, or 0
    bool timed_out = false;
    std::string out, err;
  };
  /// Runs `vmfer args...` in dir (its stdout and stderr are kept there),
  /// killing it after seconds.
  Result run(const std::vector<std::string> &args, const std::string &dir,
             double seconds) const;

  /// The library that offers each plugin ("kind id") in such a run, from
  /// `vmfer plugins`; listed once.
  const std::map<std::string, std::string> &plugins();
  /// Why such a run refuses the library ("" when it does not).
  const std::string &refusal() {
    plugins();
    return refusal_;
  }

 private:
  std::string library_;
  bool listed_ = false;
  std::map<std::string, std::string> plugins_;
  std::string refusal_;
};

}  // namespace vmfer::host::check
