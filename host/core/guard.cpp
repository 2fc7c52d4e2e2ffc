#include "core/guard.hpp"

#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <cstring>

#include "core/identity.hpp"

namespace vmfer::host {

namespace {

std::atomic<const InCall *> g_current{nullptr};
std::atomic<int> g_log_fd{-1};

void put(int fd, const char *s) {
  if (fd < 0 || !s) return;
  const ssize_t ignored = ::write(fd, s, std::strlen(s));
  (void)ignored;
}

void put_both(const char *s) {
  put(STDERR_FILENO, s);
  put(g_log_fd.load(), s);
}

const int kFatal[] = {SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT};
struct sigaction g_previous[sizeof kFatal / sizeof kFatal[0]];

const char *signal_name(int sig) {
  switch (sig) {
    case SIGSEGV:
      return "SIGSEGV";
    case SIGBUS:
      return "SIGBUS";
    case SIGFPE:
      return "SIGFPE";
    case SIGILL:
      return "SIGILL";
    case SIGABRT:
      return "SIGABRT";
    default:
      return "a fatal signal";
  }
}

extern "C" void on_fatal(int sig) {
  put_both("\nvmfer: error: ");
  put_both(signal_name(sig));
  report_current_call("");
  // Chain to what was there before (default: die with the signal).
  for (std::size_t i = 0; i < sizeof kFatal / sizeof kFatal[0]; ++i)
    if (kFatal[i] == sig) sigaction(sig, &g_previous[i], nullptr);
  raise(sig);
}

/// exit() (or quick_exit()) while a plugin call is in progress: the host
/// never ends the process from inside one, so the plugin did. Its status
/// (0, often) would pass the run for a success: name the call instead, and
/// end with kUndecidedExitCode.
extern "C" void on_exit_in_call() {
  static_assert(kUndecidedExitCode == 1, "the message names the code");
  if (!g_current.load()) return;
  report_current_call("\nvmfer: error: the process was ended by exit()");
  put_both(
      "vmfer: error: the host did not end the run; it failed (exit code 1)\n");
  _exit(kUndecidedExitCode);
}

}  // namespace

InCall::InCall(const Identity &who, const char *c)
    : InCall(who.part.c_str(), who.id.c_str(), who.file.c_str(), c) {}

InCall::InCall(const char *p, const char *id, const char *lib, const char *c)
    : part(p), plugin(id), library(lib), call(c), outer_(g_current.load()) {
  g_current.store(this);
}

InCall::~InCall() { g_current.store(outer_); }

void install_fatal_signal_handlers() {
  static bool done = false;
  if (done) return;
  done = true;
  for (std::size_t i = 0; i < sizeof kFatal / sizeof kFatal[0]; ++i) {
    struct sigaction sa {};
    sa.sa_handler = on_fatal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = SA_RESETHAND | SA_NODEFER;
    sigaction(kFatal[i], &sa, &g_previous[i]);
  }
  std::atexit(on_exit_in_call);
  std::at_quick_exit(on_exit_in_call);
}

void set_fault_log_fd(int fd) { g_log_fd.store(fd); }

void report_current_call(const char *prefix) {
  put_both(prefix);
  const InCall *c = g_current.load();
  if (!c) {
    put_both(" in the host\n");
    return;
  }
  put_both(" in ");
  put_both(c->part);
  put_both(" '");
  put_both(c->plugin);
  put_both("' (");
  put_both(c->library);
  put_both("), call ");
  put_both(c->call);
  put_both("\n");
}

}  // namespace vmfer::host
