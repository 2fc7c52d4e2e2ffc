// check/suite.hpp -- what every check of the check process uses: the Suite
// that runs named checks and reports them to the parent, Skip, EXPECT, the
// seeded draws of the calls with bad arguments, and small helpers.
#pragma once

#include <cstdint>
#include <functional>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/instances.hpp"
#include "core/loader.hpp"
#include "core/params.hpp"

namespace vmfer::host::check {

/// Thrown by a check that does not apply: reported as skipped, with the
/// reason.
struct Skip : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// Fails the running check with the message unless ok. A macro, so that
/// the message, often with the plugin's last_error(), is made only after
/// the call in the condition (a function's arguments have no order: the
/// message could report the call before).
#define EXPECT(ok, ...)                               \
  do {                                                \
    if (!(ok)) throw std::runtime_error(__VA_ARGS__); \
  } while (0)

/// Runs named checks in the child; reports through a pipe, one line each:
/// "B name" before, then "P", "S reason" or "F reason". Inside a check,
/// "C call" names a plugin call about to be made, so that the parent names
/// it when the plugin crashes.
class Suite {
 public:
  explicit Suite(int fd) : fd_(fd) {}
  void run(const std::string &name, const std::function<void()> &body);
  int failures() const { return failures_; }
  /// A line for the parent outside any check.
  void note(const std::string &line) { emit(line); }
  /// Names the plugin call the running check makes next.
  void call(const std::string &what) { emit("C " + what); }

 private:
  void emit(std::string line);
  int fd_;
  int failures_ = 0;
};

/// The plugin's parameters at their defaults.
ResolvedParams defaults(const Plugin &p);

/// A plugin's last_error(), "(NULL)" for a null pointer.
std::string err(const char *e);

bool finite(const std::vector<float> &v);

/// A float as "%.6g", or "nan", "inf", "-inf".
std::string str(float v);

/// The fixed-seed draws of the calls with bad arguments. The standard fixes
/// mt19937_64's output, so every machine makes the same calls.
class Draw {
 public:
  explicit Draw(uint64_t seed) : g_(seed) {}
  /// Uniform in 0 .. n - 1, n >= 1.
  uint32_t below(uint32_t n) { return uint32_t(g_() % n); }
  /// NaN, inf or -inf.
  float non_finite();

 private:
  std::mt19937_64 g_;
};

/// Any status but VMFER_OK, for refused calls whose contract names none.
constexpr int32_t kAnyError = -1;

/// Expects call (already made, with status st) to have been refused: not
/// VMFER_OK, the status the contract names (unless want is kAnyError), and
/// a message in last_error.
void expect_refused(int32_t st, int32_t want, const char *last_error,
                    const std::string &call);

/// Names the call, makes it, then reads its last_error (arguments have no
/// order) and expects it refused (expect_refused). The refusals of the
/// seeded bad-argument checks.
template <class Instance>
class Refuser {
 public:
  Refuser(Suite &suite, const Instance *x) : suite_(suite), x_(x) {}
  void operator()(const std::string &call, int32_t want,
                  const std::function<int32_t()> &make) const {
    suite_.call(call);
    const int32_t st = make();
    expect_refused(st, want, x_->last_error(x_), call);
  }

 private:
  Suite &suite_;
  const Instance *x_;
};

/// Creates and destroys an instance many times and fails when the resident
/// size grows by more than a few KiB per instance (check/memory.cpp).
void check_memory(Suite &suite, const std::string &who,
                  const std::function<void()> &create_destroy);

}  // namespace vmfer::host::check
