// Fault containment: which plugin call is running, for the messages of the
// signal handlers.
//
// Every call into a plugin (create, reset, step, act, update, save, ...) is
// made inside an InCall scope, which records the part, plugin id, library
// and call in a process-wide slot. A fatal signal (SIGSEGV, SIGBUS, SIGFPE,
// SIGILL, SIGABRT) then prints and logs, with async-signal-safe writes only,
// where the process died, and dies with the same signal; a second SIGINT or
// SIGTERM says which call it interrupts. exit() called by a plugin (the host
// never calls it inside a plugin call) is reported the same way and ends the
// process with kUndecidedExitCode instead of the plugin's status.
#pragma once

#include <cstddef>

#include "core/identity.hpp"

namespace vmfer::host {

/// Marks a plugin call in progress for the life of the scope (nestable).
class InCall {
 public:
  InCall(const Identity &who, const char *call);
  /// For calls made before an instance exists (library init, create).
  InCall(const char *part, const char *plugin, const char *library,
         const char *call);
  ~InCall();
  InCall(const InCall &) = delete;
  InCall &operator=(const InCall &) = delete;

  const char *part, *plugin, *library, *call;

 private:
  const InCall *outer_;
};

/// The exit code of a process that a plugin ended by exit() in a call: a
/// failed run (errors.hpp), whatever status the plugin gave.
inline constexpr int kUndecidedExitCode = 1;

/// Installs the fatal-signal handlers (once per process). They chain to the
/// handlers that were installed before (a sanitizer's, say). Also registers
/// the atexit (and at_quick_exit) handler that reports an exit() from inside
/// a plugin call.
void install_fatal_signal_handlers();

/// The file descriptor of the run's log.txt that fatal-signal messages are
/// also written to; -1 for none.
void set_fault_log_fd(int fd);

/// Writes "<prefix> in <part> '<plugin>' (<library>), call <call>" or
/// "<prefix> in the host" and a newline to stderr and the log, with
/// async-signal-safe calls only.
void report_current_call(const char *prefix);

}  // namespace vmfer::host
