// check/child.hpp -- the body of the check process: the suite on one
// library, reported to the parent through a pipe (check/suite.hpp).
#pragma once

#include <string>

namespace vmfer::host::check {

/// Loads the library with the host's own validation and runs every check
/// of each plugin it offers, writing the report lines to fd. Returns 0
/// when every check passed, else 1.
int child_main(const std::string &library, int fd);

}  // namespace vmfer::host::check
