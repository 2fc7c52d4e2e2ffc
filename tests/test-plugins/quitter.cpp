// quitter: a test plugin library whose environment ends the whole process
// in the middle of a run, as a careless plugin may (a library calling
// exit(0) on an error of its own). The host did not decide that end: the
// run's status.toml still says "running", and `vmfer sweep` must count the
// run as failed whatever its exit code.
//
// quitter-env: obs = [t / 100]; at its exit_at-th step it calls exit(0)
//   (how = "exit", which runs atexit handlers) or _exit(0) (how = "_exit",
//   which runs nothing: no handler of the host can see it).
#include <vmfer/sdk/vmfer.hpp>

#include <cstdlib>
#include <string>

#include <unistd.h>

namespace {

using namespace vmfer::sdk;

class QuitterEnv final : public Env {
 public:
  static Descriptor descriptor() {
    return {
        "quitter-env",
        "Quitting environment",
        "1.0.0",
        "Ends the process with status 0 mid-run (test double).",
        {integer("exit_at", 50, "the step that ends the process").at_least(1),
         choice("how", "exit", {"exit", "_exit"},
                "exit(0) (atexit handlers run) or _exit(0) (none runs)")}};
  }
  explicit QuitterEnv(const EnvContext &c)
      : exit_at_(c.params.integer("exit_at")),
        quick_(c.params.string("how") == "_exit") {}
  EnvSpec spec() const override { return {1, 1, 0, 100, {-1.f}, {1.f}}; }
  void reset(uint64_t, float *obs) override {
    t_ = 0;
    obs[0] = 0.f;
  }
  vmfer_step_result_t step(const float *, float *obs) override {
    if (++steps_ == exit_at_) {
      if (quick_) _exit(0);
      std::exit(0);
    }
    ++t_;
    obs[0] = float(t_) / 100.f;
    return {0.0, 0, t_ >= 100 ? 1 : 0};
  }

 private:
  int64_t exit_at_, steps_ = 0;
  bool quick_;
  uint32_t t_ = 0;
};

}  // namespace

VMFER_PLUGIN_LIBRARY(QuitterEnv)
