// Who a plugin instance is, for messages: the part it plays in a run, its
// plugin id and the library it came from. Shared by the instances
// (core/instances.hpp) and the signal guard (core/guard.hpp), which include
// this header and not each other.
#pragma once

#include <string>

namespace vmfer::host {

/// Common identity of a handle, for messages.
struct Identity {
  std::string part;  ///< "env", "algorithm", ...
  std::string id;    ///< plugin id
  std::string file;  ///< library path
  std::string name() const { return part + " '" + id + "'"; }
};

}  // namespace vmfer::host
