// `vmfer check LIBRARY...`: the ABI conformance checker for plugin authors.
//
// Each library is checked in a child process, so a plugin that crashes or
// hangs fails a check instead of taking the checker down: the parent reports
// which check was running and the signal. The suite loads the library with
// the host's own validation, then creates every plugin it offers with its
// default parameters and exercises the contract of its kind (abi/vmfer/*.h).
#pragma once

#include <string>
#include <vector>

namespace vmfer::host {

/// Runs the suite on each library; prints one line per check and a closing
/// "N passed, M failed" line, or with json one JSON document at the end
/// ({"libraries": [{"path", "checks": [{"name", "result", "message"}],
/// "warnings"}], "passed", "failed", "skipped"}). Returns 0 when every check
/// passed, else 1.
int check_libraries(const std::vector<std::string> &libraries,
                    unsigned timeout_seconds, bool json = false);

/// `vmfer check LIBRARY|FOLDER ...`: check_libraries() on the libraries
/// given, a folder standing for the *.so files in it (sorted).
int check_command(const std::vector<std::string> &libraries_or_folders,
                  unsigned timeout_seconds, bool json = false);

}  // namespace vmfer::host
