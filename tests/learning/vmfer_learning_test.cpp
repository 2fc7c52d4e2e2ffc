// vMFER end to end: TD3 with its actor batches drawn by the vMF samplers
// learns the pendulum through the real host, like the TD3 baseline does.
// Fails when learning breaks (the threshold is far above a random policy's
// -1200 and what a broken actor update reaches).
#include <catch2/catch.hpp>

#include <algorithm>
#include <string>
#include <vector>

#include "../support/csv.hpp"
#include "../support/process.hpp"

using namespace vmfer::test;

namespace {

/// Runs the built-in default (TD3 on the pendulum, 10k steps, an evaluation
/// of 10 episodes every 1000 steps) with the given actor sampler and the
/// given extra overrides, and returns the evaluation returns.
std::vector<double> returns(const std::string &actor_sampler,
                            const std::string &overrides = "") {
  TempDir tmp;
  const std::string cmd = "env -u VMFER_PLUGIN_PATH " + sh(VMFER_EXE) +
                          " train --set actor_sampler.plugin=" + actor_sampler +
                          overrides + " --set run.progress=off --out " +
                          sh(tmp / "run");
  const Result r = run(cmd);
  INFO(r.err);
  REQUIRE(r.code == 0);
  const Csv eval = read_csv(tmp / "run/eval.csv");
  const Csv train = read_csv(tmp / "run/train.csv");
  if (actor_sampler != "same") {
    // The sampler really drew the actor batches: its diagnostics are logged.
    CHECK(train.has("actor_sampler/kappa_mean"));
    CHECK(train.has("actor_sampler/ess_frac"));
  }
  return eval.column("return_mean");
}

/// Learning happened: the first evaluation is poor (a random policy scores
/// about -1200) and some evaluation within the run is above -250.
void check_learned(const std::vector<double> &r) {
  REQUIRE(r.size() == 10);
  INFO("evaluation returns: " << Catch::Detail::stringify(r));
  CHECK(r.front() < -700.0);
  CHECK(*std::max_element(r.begin(), r.end()) > -250.0);
}

}  // namespace

TEST_CASE("the built-in default, TD3 + vmf-uncertainty, learns the pendulum",
          "[learning][vmf]") {
  check_learned(returns("vmf-uncertainty"));
}

// At 128-128 networks, a third of the default's cost: of seeds 0-11 every
// run passes, its best evaluation between -177 and -130.
TEST_CASE("TD3 + vmf-rank learns the pendulum", "[learning][vmf]") {
  check_learned(returns("vmf-rank", " --set \"algorithm.hidden=[128,128]\""));
}
