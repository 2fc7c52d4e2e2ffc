// Errors of the host, by exit code: configuration (2) and run time (1).
#pragma once

#include <stdexcept>
#include <string>

namespace vmfer::host {

/// A usage or configuration error: bad CLI input, bad TOML, unknown plugin,
/// a schema violation, an incompatible combination of plugins. Exit code 2.
struct ConfigError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// A failure while running: a plugin call failed, an environment produced
/// non-finite values, a file could not be written. Exit code 1.
struct RunError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// A plugin instance cannot save its state (save() returned
/// VMFER_ERROR_UNSUPPORTED): its run cannot be checkpointed.
struct SaveUnsupported : RunError {
  using RunError::RunError;
};

}  // namespace vmfer::host
