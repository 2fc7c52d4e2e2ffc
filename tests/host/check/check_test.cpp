// `vmfer check` on the samplers of tests/test-plugins/careless.cpp: one
// valid prioritised sampler, and one library per mistake a new sampler
// author makes, each of which a named check must fail with its message.
#include <catch2/catch.hpp>

#include <fstream>
#include <string>

#include "../../support/process.hpp"

using vmfer::test::Result;
using vmfer::test::run;
using vmfer::test::sh;
using vmfer::test::TempDir;

namespace {

const std::string kExe = VMFER_EXE;
const std::string kTestPlugins = VMFER_TEST_PLUGIN_DIR;

/// `vmfer check` on the test plugin library vmfer-NAME.so.
Result check(const std::string &name) {
  return run("env -u VMFER_PLUGIN_PATH " + sh(kExe) + " check " +
             sh(kTestPlugins + "/vmfer-" + name + ".so"));
}

}  // namespace

TEST_CASE("vmfer check passes the valid careless sampler", "[cli][check]") {
  // The checks below are not vacuous: the same sampler without a flaw
  // passes every one of them, after feedback too.
  const Result r = check("careless");
  INFO(r.out);
  CHECK(r.code == 0);
  CHECK_THAT(r.out,
             Catch::Contains("ok    sampler careless: the feedback it consumes "
                             "agrees with the descriptor's needs") &&
                 Catch::Contains("ok    sampler careless: ignores feedback "
                                 "about stale generations (seeded rounds)") &&
                 Catch::Contains("ok    sampler careless: importance weights "
                                 "stay in (0, 1] after varied feedback "
                                 "(seeded rounds)") &&
                 Catch::Contains(" passed, 0 failed"));
}

TEST_CASE("vmfer check refuses a sampler info() whose reserved field is set",
          "[cli][check]") {
  const Result r = check("careless-reserved");
  INFO(r.out);
  CHECK(r.code == 1);
  CHECK_THAT(r.out, Catch::Contains("FAIL  sampler careless-reserved: creates "
                                    "with default parameters and valid info: "
                                    "sampler 'careless-reserved' (") &&
                        Catch::Contains("): info() has reserved = 1, which "
                                        "must be zero"));
}

TEST_CASE(
    "vmfer check fails a sampler whose feedback kinds and descriptor needs "
    "disagree, and vmfer train refuses it",
    "[cli][check]") {
  // TD errors in the descriptor's needs only: info() consumes nothing, so
  // the host would never send it feedback.
  const Result only = check("careless-needs-only");
  INFO(only.out);
  CHECK(only.code == 1);
  const std::string why =
      "the descriptor's needs list feedback kind vmfer.feedback.td-error/1, "
      "which info() does not consume, so the sampler would never receive it "
      "(descriptor needs: vmfer.feedback.td-error/1; info() feedback: none)";
  CHECK_THAT(only.out,
             Catch::Contains("FAIL  sampler careless-needs-only: creates with "
                             "default parameters and valid info: ") &&
                 Catch::Contains(why));

  // At run time the host refuses it with the same message.
  TempDir tmp;
  const std::string config = tmp / "config.toml";
  std::ofstream(config)
      << "[run]\nsteps = 300\nwarmup_steps = 100\n"
         "progress = \"off\"\n[env]\nplugin = \"pendulum\"\n"
         "[algorithm]\nplugin = \"random\"\n"
         "[critic_sampler]\nplugin = \"careless-needs-only\"\n";
  const Result train =
      run("VMFER_PLUGIN_PATH=" + sh(kTestPlugins) + " " + sh(kExe) + " train " +
          sh(config) + " --out " + sh(tmp / "run"));
  INFO(train.err);
  CHECK(train.code != 0);
  CHECK_THAT(train.err,
             Catch::Contains("careless-needs-only") && Catch::Contains(why));

  // TD errors consumed, and needed to be created, but not in the needs.
  const Result unlisted = check("careless-unlisted");
  INFO(unlisted.out);
  CHECK(unlisted.code == 1);
  CHECK_THAT(unlisted.out,
             Catch::Contains("FAIL  sampler careless-unlisted: the feedback it "
                             "consumes agrees with the descriptor's needs: "
                             "info() consumes vmfer.feedback.td-error/1 and "
                             "the sampler cannot be created without it (") &&
                 Catch::Contains("), but the descriptor's needs do not list it "
                                 "(descriptor needs: none; info() feedback: "
                                 "vmfer.feedback.td-error/1)") &&
                 Catch::Contains(" 1 failed"));
}

TEST_CASE("vmfer check fails a sampler that applies stale feedback",
          "[cli][check]") {
  const Result r = check("careless-stale");
  INFO(r.out);
  CHECK(r.code == 1);
  CHECK_THAT(
      r.out,
      Catch::Contains("FAIL  sampler careless-stale: ignores feedback "
                      "about stale generations (seeded rounds): after ") &&
          Catch::Contains(
              " rounds of feedback that differ only in the "
              "vmfer.feedback.td-error/1 values of entries about stale "
              "generations, the draws differ: feedback about a stale "
              "generation was applied (it must be ignored)") &&
          Catch::Contains(" 1 failed"));
}

TEST_CASE("vmfer check fails importance weights above 1 after feedback",
          "[cli][check]") {
  // Before any feedback every weight is 1, so only the rounds of feedback
  // (and the short training run) find them.
  const Result r = check("careless-heavy");
  INFO(r.out);
  CHECK(r.code == 1);
  CHECK_THAT(r.out, Catch::Contains("ok    sampler careless-heavy: samples "
                                    "inserted slots with weights in (0, 1]"));
  CHECK_THAT(r.out,
             Catch::Contains("FAIL  sampler careless-heavy: importance weights "
                             "stay in (0, 1] after varied feedback (seeded "
                             "rounds): importance weight ") &&
                 Catch::Contains(" rounds of feedback is outside (0, 1]"));
}
