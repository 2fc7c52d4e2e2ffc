// check/output.hpp -- where the results of `vmfer check` go: one line per
// check as they come (text), or one JSON document at the end (--json), for
// tools.
#pragma once

#include <string>
#include <vector>

namespace vmfer::host::check {

class Output {
 public:
  explicit Output(bool json) : json_(json) {}
  /// Starts the results of a library.
  void library(const std::string &path);
  /// result: "ok", "fail" or "skip".
  void check(const std::string &result, const std::string &name,
             const std::string &message);
  void warning(const std::string &text);
  /// Prints the closing line (text) or the document (json); 0 when no
  /// check failed, else 1.
  int finish() const;

 private:
  std::string document() const;
  struct Check {
    std::string result, name, message;
  };
  struct Lib {
    std::string path;
    std::vector<Check> checks;
    std::vector<std::string> warnings;
  };
  bool json_;
  std::vector<Lib> libs_;
  int passed_ = 0, failed_ = 0, skipped_ = 0;
};

}  // namespace vmfer::host::check
