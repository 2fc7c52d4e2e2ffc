// The `vmfer` program as users meet it: subcommands, exit codes, the run
// folder, and a clear error (with file and line) for every kind of bad input.
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <toml++/toml.h>

#include "../support/csv.hpp"
#include "../support/process.hpp"

using vmfer::test::Result;
using vmfer::test::run;
using vmfer::test::sh;
using vmfer::test::slurp;
using vmfer::test::TempDir;
namespace fs = std::filesystem;

namespace {

const std::string kExe = VMFER_EXE;
const std::string kTestPlugins = VMFER_TEST_PLUGIN_DIR;

/// vmfer with the test plugins on VMFER_PLUGIN_PATH.
Result cli(const std::string &args, bool test_plugins = true) {
  const std::string env = test_plugins
                              ? "VMFER_PLUGIN_PATH=" + sh(kTestPlugins) + " "
                              : "env -u VMFER_PLUGIN_PATH ";
  return run(env + sh(kExe) + " " + args);
}

std::string write(const TempDir &dir, const std::string &name,
                  const std::string &text) {
  const std::string path = dir / name;
  std::ofstream(path) << text;
  return path;
}

const char *kProbeConfig = R"(
[run]
steps = 1500
warmup_steps = 100
batch_size = 32
eval_every = 500
eval_episodes = 2
log_every = 250
progress = "off"
[env]
plugin = "probe-env"
[algorithm]
plugin = "probe-alg"
)";

}  // namespace

TEST_CASE("vmfer plugins lists the built-in plugins", "[cli]") {
  const Result r = cli("plugins", false);
  REQUIRE(r.code == 0);
  CHECK_THAT(r.out, Catch::Contains("sampler") && Catch::Contains("uniform"));
  CHECK_THAT(r.out, Catch::Contains("env") && Catch::Contains("pendulum"));
  CHECK_THAT(r.out, Catch::Contains("algorithm") && Catch::Contains("random"));
  CHECK_THAT(r.out, Catch::Contains("vmfer-pendulum.so"));
  CHECK(r.err.empty());
}

TEST_CASE("vmfer plugins searches the per-user folder of XDG_DATA_HOME",
          "[cli][loader]") {
  TempDir tmp;
  const std::string user = tmp / "data/vmfer/plugins";
  std::filesystem::create_directories(user);
  std::filesystem::copy_file(kTestPlugins + "/vmfer-probe.so",
                             user + "/vmfer-probe.so");
  const std::string env =
      "env -u VMFER_PLUGIN_PATH XDG_DATA_HOME=" + sh(tmp / "data") + " " +
      sh(kExe) + " ";
  const Result r = run(env + "plugins");
  REQUIRE(r.code == 0);
  CHECK_THAT(r.out, Catch::Contains("probe-env") &&
                        Catch::Contains(user + "/vmfer-probe.so"));
  CHECK_THAT(r.out, Catch::Contains(user + " (per user)"));
  // A missing folder is no error, and is said to be absent.
  const Result none =
      run("env -u VMFER_PLUGIN_PATH XDG_DATA_HOME=" + sh(tmp / "nowhere") +
          " " + sh(kExe) + " plugins");
  REQUIRE(none.code == 0);
  CHECK_THAT(none.out, !Catch::Contains("probe-env") &&
                           Catch::Contains("(per user, absent)"));
  CHECK(none.err.empty());
}

TEST_CASE("vmfer plugins and describe show what a plugin offers and needs",
          "[cli]") {
  const Result list = cli("plugins", false);
  REQUIRE(list.code == 0);
  CHECK_THAT(list.out, Catch::Contains("offers vmfer.sampler.refresh/1"));
  CHECK_THAT(list.out, Catch::Contains("needs  vmfer.feedback.td-error/1"));
  // td3 is built with this test (NEEDS_PLUGINS): missing, it fails.
  const Result td3 = cli("describe td3", false);
  REQUIRE(td3.code == 0);
  CHECK_THAT(td3.out, Catch::Contains("offers: vmfer.algorithm.feedback/1, "
                                      "vmfer.algorithm.critic-values/1, "
                                      "vmfer.feedback.action-gradients/1, "
                                      "vmfer.feedback.actor-actions/1, "
                                      "vmfer.feedback.actor-weights/1"));
  CHECK_THAT(td3.out, Catch::Contains("needs:  nothing"));
  const Result vmf = cli("describe vmf-rank", false);
  REQUIRE(vmf.code == 0);
  CHECK_THAT(vmf.out,
             Catch::Contains("needs:  vmfer.feedback.action-gradients/1"));
}

TEST_CASE("vmfer describe shows a plugin's parameters", "[cli]") {
  const Result r = cli("describe pendulum", false);
  REQUIRE(r.code == 0);
  CHECK_THAT(r.out, Catch::Contains("max_torque") &&
                        Catch::Contains("float >= 1e-06"));
  CHECK_THAT(r.out,
             Catch::Contains("max_episode_steps") && Catch::Contains("200"));

  const Result bad = cli("describe pendulun", false);
  CHECK(bad.code == 2);
  CHECK_THAT(bad.err, Catch::Contains("no plugin 'pendulun'") &&
                          Catch::Contains("did you mean 'pendulum'"));
}

TEST_CASE("usage errors exit with code 2", "[cli]") {
  CHECK(cli("", false).code == 2);
  CHECK(cli("frobnicate", false).code == 2);
  CHECK(cli("train --no-such-flag", false).code == 2);
  CHECK(cli("--help", false).code == 0);
}

TEST_CASE("train runs the built-in default and writes the run folder",
          "[cli][train]") {
  TempDir tmp;
  const std::string out = tmp / "run";
  const Result r = cli(
      "train --set run.steps=1200 --set run.eval_every=600 --out " + sh(out),
      false);
  INFO(r.err);
  REQUIRE(r.code == 0);
  REQUIRE(fs::exists(out + "/config.toml"));
  const std::string eval = slurp(out + "/eval.csv");
  CHECK(eval.rfind("step,return_mean,return_std,", 0) == 0);
  CHECK_THAT(eval, Catch::Contains("\n600,") && Catch::Contains("\n1200,"));
  const std::string train = slurp(out + "/train.csv");
  CHECK(train.rfind("step,wall_time_s,cpu_time_s,steps_per_s", 0) == 0);
  // The resolved configuration is valid TOML with every default filled in.
  const toml::table cfg = toml::parse_file(out + "/config.toml");
  CHECK(cfg["run"]["steps"].value<int64_t>() == 1200);
  CHECK(cfg["env"]["plugin"].value<std::string>() == "pendulum");
  CHECK(cfg["env"]["g"].value<double>() == 10.0);
  CHECK(cfg["critic_sampler"]["plugin"].value<std::string>() == "uniform");
  CHECK(fs::exists(out + "/log.txt"));
}

TEST_CASE("train refuses to reuse a run folder that holds files",
          "[cli][train]") {
  TempDir tmp;
  const std::string out = tmp / "run";
  fs::create_directories(out);
  write(tmp, "run/eval.csv", "precious\n");
  const Result r = cli("train --set run.steps=10 --out " + sh(out), false);
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Catch::Contains("already exists and is not empty"));
  CHECK(slurp(out + "/eval.csv") == "precious\n");
}

TEST_CASE("broken plugin libraries are refused with file and reason",
          "[cli][loader]") {
  const Result r = cli("plugins");
  REQUIRE(r.code == 0);
  CHECK_THAT(r.err,
             Catch::Contains("broken-no-entry.so: no 'vmfer_entry' symbol"));
  CHECK_THAT(r.err,
             Catch::Contains("broken-major.so: incompatible ABI major version "
                             "(library ABI 2.0.0, host ABI 1.0.0)"));
  CHECK_THAT(
      r.err,
      Catch::Contains("broken-minor.so: built for a newer ABI minor version"));
  CHECK_THAT(r.err,
             Catch::Contains("broken-null-factory-fn.so: entry has a NULL"));
  CHECK_THAT(r.err, Catch::Contains("broken-init.so: init failed") &&
                        Catch::Contains("licence file not found"));
  CHECK_THAT(r.err, Catch::Contains(
                        "broken-bad-id.so: env descriptor 0: a plugin id"));
  CHECK_THAT(r.err, Catch::Contains("broken-bad-offers.so: env descriptor 0: "
                                    "plugin 'broken-bad-offers': offers[0] = "
                                    "'vmfer.env.render' is not an id"));
  CHECK_THAT(r.err,
             Catch::Contains("broken-bad-version.so: env descriptor 0: plugin "
                             "'broken-bad-version': version '1.2' is not of "
                             "the form MAJOR.MINOR.PATCH"));
  CHECK_THAT(r.out, !Catch::Contains("broken-bad-version"));
  CHECK_THAT(r.err,
             Catch::Contains(
                 "duplicate-pendulum.so: env 'pendulum' is also offered by") &&
                 Catch::Contains("vmfer-pendulum.so"));
  // The good plugins still load.
  CHECK_THAT(r.out,
             Catch::Contains("probe-env") && Catch::Contains("broken-create") &&
                 Catch::Contains("pendulum") && Catch::Contains("uniform"));
}

TEST_CASE("a plugin whose create fails stops the run with its own message",
          "[cli][loader]") {
  TempDir tmp;
  const Result r =
      cli("train --set env.plugin=broken-create --out " + sh(tmp / "run"));
  CHECK(r.code == 2);
  CHECK_THAT(r.err,
             Catch::Contains("env 'broken-create' could not be created") &&
                 Catch::Contains("cannot open the simulator device /dev/sim0"));
}

TEST_CASE("an instance with a NULL required function is refused",
          "[cli][loader]") {
  TempDir tmp;
  const Result r =
      cli("train --set env.plugin=broken-null-step --out " + sh(tmp / "run"));
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Catch::Contains("NULL required function(s): step"));
}

TEST_CASE("a non-finite observation stops the run with step and plugin id",
          "[cli][train]") {
  TempDir tmp;
  const std::string out = tmp / "run";
  const Result r = cli(
      "train --set env.plugin=broken-nan-obs --set run.progress=off --out " +
      sh(out));
  CHECK(r.code == 1);
  CHECK_THAT(r.err,
             Catch::Contains(
                 "env 'broken-nan-obs' returned a non-finite observation[0]") &&
                 Catch::Contains("at step 3"));
  // Nothing is lost: the folder keeps the resolved config and the error.
  CHECK(fs::exists(out + "/config.toml"));
  CHECK_THAT(slurp(out + "/log.txt"),
             Catch::Contains("non-finite observation"));
}

TEST_CASE("configuration errors name the file, line and key", "[cli][config]") {
  TempDir tmp;
  SECTION("malformed TOML") {
    const std::string f =
        write(tmp, "bad.toml", "[run]\nsteps = 10\nseed = = 3\n");
    const Result r = cli("train " + sh(f));
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Catch::Contains("bad.toml:3:") &&
                          Catch::Contains("TOML syntax error"));
  }
  SECTION("unknown key, with the closest valid key") {
    const std::string f =
        write(tmp, "c.toml",
              "[run]\nstepz = 10\n[env]\nplugin = "
              "\"pendulum\"\n[algorithm]\nplugin = \"random\"\n");
    const Result r = cli("train " + sh(f));
    CHECK(r.code == 2);
    CHECK_THAT(r.err,
               Catch::Contains("c.toml:2:1: [run] unknown key 'stepz'") &&
                   Catch::Contains("did you mean 'steps'?"));
  }
  SECTION("unknown plugin parameter") {
    const std::string f = write(tmp, "c.toml",
                                "[env]\nplugin = \"pendulum\"\nmax_torqe = "
                                "3.0\n[algorithm]\nplugin = \"random\"\n");
    const Result r = cli("train " + sh(f));
    CHECK(r.code == 2);
    CHECK_THAT(
        r.err,
        Catch::Contains(
            "c.toml:3:1: [env] unknown key 'max_torqe' for env 'pendulum'") &&
            Catch::Contains("did you mean 'max_torque'?"));
  }
  SECTION("wrong type") {
    const std::string f =
        write(tmp, "c.toml",
              "[run]\nsteps = \"many\"\n[env]\nplugin = "
              "\"pendulum\"\n[algorithm]\nplugin = \"random\"\n");
    const Result r = cli("train " + sh(f));
    CHECK(r.code == 2);
    CHECK_THAT(r.err,
               Catch::Contains(
                   "c.toml:2:9: [run] steps: expected int >= 1, got a string"));
  }
  SECTION("out of range") {
    const std::string f =
        write(tmp, "c.toml",
              "[run]\nbatch_size = 0\n[env]\nplugin = "
              "\"pendulum\"\n[algorithm]\nplugin = \"random\"\n");
    const Result r = cli("train " + sh(f));
    CHECK(r.code == 2);
    CHECK_THAT(
        r.err,
        Catch::Contains("[run] batch_size: expected int in [1, 65536], got 0"));
  }
  SECTION("unknown plugin id lists the ids that exist") {
    const Result r = cli("train --set algorithm.plugin=rando");
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Catch::Contains(
                          "--set algorithm.plugin=rando: [algorithm] unknown "
                          "algorithm plugin 'rando'; available: ") &&
                          Catch::Contains("probe-alg, probe-her-alg, random") &&
                          Catch::Contains("did you mean 'random'?"));
  }
  SECTION("--set goes through the same checks") {
    Result r = cli("train --set run.stepz=5");
    CHECK(r.code == 2);
    CHECK_THAT(r.err,
               Catch::Contains("--set run.stepz=5: [run] unknown key 'stepz'"));
    r = cli("train --set rn.steps=5");
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Catch::Contains("unknown table 'rn'") &&
                          Catch::Contains("did you mean 'run'"));
    r = cli("train --set env.max_torque=-1");
    CHECK(r.code == 2);
    CHECK_THAT(r.err,
               Catch::Contains("--set env.max_torque=-1: [env] max_torque: "
                               "expected float >= 1e-06, got -1"));
    r = cli("train --set run.steps");
    CHECK(r.code == 2);
  }
  SECTION("keys beside actor_sampler = \"same\" are an error") {
    const Result r = cli(
        "train --set actor_sampler.plugin=same --set actor_sampler.draws=3");
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Catch::Contains("has no meaning with plugin = \"same\""));
  }
  SECTION("a configuration file that does not exist") {
    const Result r = cli("train " + sh(tmp / "nope.toml"));
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Catch::Contains("nope.toml: no such configuration file"));
  }
  SECTION("an unknown top-level table") {
    const std::string f =
        write(tmp, "c.toml", "[envv]\nplugin = \"pendulum\"\n");
    const Result r = cli("train " + sh(f));
    CHECK(r.code == 2);
    CHECK_THAT(r.err,
               Catch::Contains("c.toml:1:2: unknown table or key 'envv'") &&
                   Catch::Contains("did you mean 'env'"));
  }
}

TEST_CASE("plugin_paths in the config add plugin folders", "[cli][loader]") {
  TempDir tmp;
  const std::string f = write(tmp, "c.toml",
                              std::string("plugin_paths = [") + "\"" +
                                  kTestPlugins + "\"]\n" + kProbeConfig);
  const Result r = cli("train " + sh(f) + " --out " + sh(tmp / "run"), false);
  INFO(r.err);
  CHECK(r.code == 0);
}

TEST_CASE(
    "the loop keeps terminated and truncated apart and stores true successors",
    "[cli][train]") {
  TempDir tmp;
  const std::string f = write(tmp, "probe.toml", kProbeConfig);
  SECTION("actor reuses the critic batch") {
    const Result r = cli("train " + sh(f) + " --out " + sh(tmp / "run"));
    INFO(r.err);
    REQUIRE(r.code == 0);
    const std::string train = slurp(tmp / "run/train.csv");
    REQUIRE_THAT(train, Catch::Contains("algorithm/terminal_fraction"));
    // Terminal transitions were seen (the check is not vacuous) and the
    // actor was updated.
    const toml::table cfg = toml::parse_file(tmp / "run/config.toml");
    CHECK(cfg["actor_sampler"]["plugin"].value<std::string>() == "same");
    const auto last = train.substr(train.rfind('\n', train.size() - 2) + 1);
    CHECK_THAT(train, Catch::Contains("algorithm/actor_updates"));
    CHECK(last.find(",0,") == std::string::npos);
  }
  SECTION("the actor stream has its own sampler") {
    const Result r =
        cli("train " + sh(f) + " --set actor_sampler.plugin=uniform --out " +
            sh(tmp / "run"));
    INFO(r.err);
    CHECK(r.code == 0);
  }
}

TEST_CASE("an action-gradient sampler needs an algorithm that offers gradients",
          "[cli][train]") {
  TempDir tmp;
  const std::string f = write(tmp, "probe.toml", kProbeConfig);
  SECTION("refused at start-up when the extension is missing") {
    const Result r =
        cli("train " + sh(f) +
            " --set actor_sampler.plugin=probe-grad-sampler --out " +
            sh(tmp / "run"));
    CHECK(r.code == 2);
    CHECK_THAT(r.err,
               Catch::Contains(
                   "actor_sampler 'probe-grad-sampler' could not be created") &&
                   Catch::Contains("needs the per-critic action gradients "
                                   "(vmfer.feedback.action-gradients/1"
                                   "), which this stream does not deliver"));
  }
  SECTION("fed with correctly shaped gradients when it is there") {
    const Result r =
        cli("train " + sh(f) +
            " --set env.plugin=pendulum --set algorithm.plugin=random"
            " --set actor_sampler.plugin=probe-grad-sampler --out " +
            sh(tmp / "run"));
    INFO(r.err);
    REQUIRE(r.code == 0);
    CHECK_THAT(slurp(tmp / "run/train.csv"),
               Catch::Contains("actor_sampler/updates") &&
                   Catch::Contains("actor_sampler/samples"));
  }
}

TEST_CASE("hindsight relabelling recomputes rewards for the new goals",
          "[cli][her]") {
  TempDir tmp;
  const std::string base =
      "train --set env.plugin=probe-goal-env --set "
      "algorithm.plugin=probe-her-alg --set actor_sampler.plugin=same"
      " --set run.steps=2000 --set run.warmup_steps=200 --set run.batch_size=64"
      " --set run.log_every=2000 --set run.eval_episodes=2 --set "
      "run.progress=off";
  auto success_fraction = [](const std::string &path) {
    return vmfer::test::read_csv(path)
        .column("algorithm/success_fraction")
        .back();
  };
  const Result plain = cli(base + " --out " + sh(tmp / "plain"));
  INFO(plain.err);
  REQUIRE(plain.code == 0);
  const Result her =
      cli(base + " --set replay.her=future --out " + sh(tmp / "her"));
  INFO(her.err);
  REQUIRE(her.code == 0);
  const std::string her_csv = slurp(tmp / "her/train.csv");
  CHECK_THAT(her_csv, Catch::Contains("replay/relabelled_fraction") &&
                          Catch::Contains("episode_success_mean"));
  CHECK_THAT(slurp(tmp / "her/eval.csv"), Catch::Contains(",2,"));
  // The probe's policy rarely reaches its goals; relabelled goals are reached
  // by construction, so HER raises the fraction of rewarded transitions.
  const double without = success_fraction(tmp / "plain/train.csv");
  const double with = success_fraction(tmp / "her/train.csv");
  CHECK(without >= 0.0);
  CHECK(with > without + 0.2);

  const Result bad =
      cli("train --set replay.her=future --out " + sh(tmp / "bad"));
  CHECK(bad.code == 2);
  CHECK_THAT(bad.err, Catch::Contains("needs a goal-conditioned environment"));
}

TEST_CASE("vmfer check runs the contract suite and survives a crashing plugin",
          "[cli][check]") {
  const Result good =
      cli("check " + sh(std::string(VMFER_PLUGIN_DIR) + "/vmfer-pendulum.so"),
          false);
  CHECK(good.code == 0);
  CHECK_THAT(good.out,
             Catch::Contains(
                 "ok    env pendulum: save then load resumes identically"));
  CHECK_THAT(good.out, Catch::Contains(" passed, 0 failed"));

  const Result crash =
      cli("check " + sh(kTestPlugins + "/broken-crash.so"), false);
  CHECK(crash.code == 1);
  // The crash is reported against the check that was running; a sanitizer
  // build catches the null store itself and exits instead of dying of SIGSEGV.
  CHECK_THAT(
      crash.out,
      Catch::Contains(
          "FAIL  env broken-crash: an episode ends by max_episode_steps") &&
          (Catch::Contains(
               "died of signal 11 (Segmentation fault): the plugin crashed") ||
           Catch::Contains("the check process exited (code")));
  CHECK_THAT(crash.out, Catch::Contains("3 passed, 1 failed"));

  // An id that an installed plugin already offers is a warning (this
  // minimal test double fails other checks of its own); a built-in library
  // checked in place is not its own duplicate.
  const Result dup =
      cli("check " + sh(kTestPlugins + "/duplicate-pendulum.so"), false);
  CHECK_THAT(dup.out, Catch::Contains("warn  env 'pendulum' is also offered "
                                      "by ") &&
                          Catch::Contains("vmfer-pendulum.so"));
  CHECK_THAT(good.out, !Catch::Contains("warn"));

  // Two instances that share one state fail the interleaving check; the
  // per-instance version of the same plugin passes it.
  const Result shared =
      cli("check " + sh(kTestPlugins + "/broken-shared-state.so"), false);
  CHECK_THAT(shared.out,
             Catch::Contains("FAIL  env broken-shared-state: two live "
                             "instances stepped in turn do not interfere") &&
                 Catch::Contains("instances share state"));
  CHECK_THAT(dup.out, Catch::Contains("ok    env pendulum: two live instances "
                                      "stepped in turn do not interfere"));

  // --json: one document with every result, which python's parser reads.
  TempDir tmp;
  const std::string json_file = tmp / "check.json";
  const Result js =
      cli("check --json " + sh(kTestPlugins + "/duplicate-pendulum.so") + " " +
              sh(std::string(VMFER_PLUGIN_DIR) + "/vmfer-pendulum.so"),
          false);
  CHECK(js.code == 1);  // the test double fails some checks
  std::ofstream(json_file) << js.out;
  const Result parsed =
      run("python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); "
          "l=d[\"libraries\"]; "
          "print(len(l), d[\"failed\"] > 0, len(l[0][\"warnings\"]), "
          "all(c[\"result\"] == \"ok\" or c[\"result\"] == \"skip\" "
          "for c in l[1][\"checks\"]), l[1][\"checks\"][0][\"name\"])' " +
          sh(json_file));
  INFO(parsed.err);
  CHECK(parsed.out == "2 True 1 True loads and validates " +
                          std::string(VMFER_PLUGIN_DIR) +
                          "/vmfer-pendulum.so\n");

  const Result refused =
      cli("check " + sh(kTestPlugins + "/broken-major.so"), false);
  CHECK(refused.code == 1);
  CHECK_THAT(refused.out, Catch::Contains("incompatible ABI major version"));
  const Result version =
      cli("check " + sh(kTestPlugins + "/broken-bad-version.so"), false);
  CHECK(version.code == 1);
  CHECK_THAT(version.out, Catch::Contains("version '1.2' is not of the form "
                                          "MAJOR.MINOR.PATCH"));
}

TEST_CASE(
    "vmfer check finds a leak and a crash on a NaN argument that only its "
    "deeper checks reach",
    "[cli][check]") {
  // The same valid algorithm without a flaw passes every check, the short
  // training run included.
  const Result good =
      cli("check " + sh(kTestPlugins + "/vmfer-fragile.so"), false);
  CHECK(good.code == 0);
  CHECK_THAT(good.out,
             Catch::Contains("ok    algorithm fragile: bad arguments are "
                             "refused with a message (seeded calls)") &&
                 Catch::Contains("ok    algorithm fragile: a short training "
                                 "run ends with a finite evaluation"));

  // 64 KiB kept per instance. A sanitizer build skips the memory check
  // (freed memory waits in AddressSanitizer's quarantine).
  const Result leak =
      cli("check " + sh(kTestPlugins + "/vmfer-fragile-leak.so"), false);
  const std::string memory =
      "algorithm fragile-leak: repeated create and destroy does not grow "
      "memory";
  if (leak.out.find("skip  " + memory + " (AddressSanitizer") ==
      std::string::npos) {
    CHECK(leak.code == 1);
    CHECK_THAT(leak.out, Catch::Contains("FAIL  " + memory +
                                         ": the resident size grew by") &&
                             Catch::Contains(" 1 failed"));
    CHECK_THAT(good.out, Catch::Contains("ok    algorithm fragile: repeated "
                                         "create and destroy does not grow "
                                         "memory"));
  }

  // A crash in act() on a NaN observation is reported against the check
  // and the call; a sanitizer build reports the null store and exits.
  const Result crash =
      cli("check " + sh(kTestPlugins + "/vmfer-fragile-crash-nan.so"), false);
  CHECK(crash.code == 1);
  CHECK_THAT(crash.out,
             Catch::Contains("FAIL  algorithm fragile-crash-nan: bad "
                             "arguments are refused with a message (seeded "
                             "calls): the check process ") &&
                 (Catch::Contains("died of signal 11 (Segmentation fault): "
                                  "the plugin crashed in act (") ||
                  Catch::Contains("exited (code")) &&
                 Catch::Contains("] = nan"));
}

TEST_CASE(
    "vmfer check rechecks an action gradient at smaller steps before "
    "failing it",
    "[cli][check]") {
  // Two kinks within 1e-3 of the actor's action, one on each side, make the
  // forward and backward differences agree on a value that is not the
  // gradient; at a smaller step the correct gradients match.
  const Result good =
      cli("check " + sh(kTestPlugins + "/vmfer-kinked.so"), false);
  INFO(good.out);
  CHECK(good.code == 0);
  CHECK_THAT(good.out, Catch::Contains("ok    algorithm kinked: action "
                                       "gradients match differences of the "
                                       "critic values"));
  // Gradients of the other critic disagree at every step.
  const Result swapped =
      cli("check " + sh(kTestPlugins + "/vmfer-kinked-swapped.so"), false);
  INFO(swapped.out);
  CHECK(swapped.code == 1);
  CHECK_THAT(swapped.out,
             Catch::Contains("FAIL  algorithm kinked-swapped: action "
                             "gradients match differences of the critic "
                             "values: critic 0, sample 0, action 0: the "
                             "gradient is -0.75, the central difference of "
                             "q_values 0.5") &&
                 Catch::Contains(" at step 0.001, 0.") &&
                 Catch::Contains(" at step 0.00025 and 0.") &&
                 Catch::Contains(" at step 6.25e-05\n") &&
                 Catch::Contains(" 1 failed"));
  // Kinks at every sample: correct gradients, but more entries to recheck
  // than the checker allows (a tenth of 2 x 16 x 2).
  const Result everywhere =
      cli("check " + sh(kTestPlugins + "/vmfer-kinked-everywhere.so"), false);
  INFO(everywhere.out);
  CHECK(everywhere.code == 1);
  CHECK_THAT(everywhere.out,
             Catch::Contains("FAIL  algorithm kinked-everywhere: action "
                             "gradients match differences of the critic "
                             "values: more than a tenth of the entries (7 of "
                             "64) differ from the central difference of "
                             "q_values at step 0.001, too many to recheck at "
                             "smaller steps; the last: critic 0, sample 3, "
                             "action 0: the gradient is 0.5, the central "
                             "difference of q_values 40.") &&
                 Catch::Contains(" 1 failed"));
}

TEST_CASE(
    "vmfer check: the time limit is bounded and a killed checker "
    "leaves no child",
    "[cli][check]") {
  const Result zero = cli(
      "check --timeout 0 " + sh(kTestPlugins + "/broken-hang-step.so"), false);
  CHECK(zero.code == 2);  // 0 would have meant no limit at all
  CHECK_THAT(zero.err, Catch::Contains("--timeout"));
  const Result help = cli("check --help", false);
  CHECK(help.code == 0);
  CHECK_THAT(help.out, Catch::Contains("=120"));  // the default is shown

  // The check process hangs in the plugin's step; SIGKILL the checker and
  // the hanging child must go too (a zombie waiting to be reaped is gone).
  const std::string script =
      sh(kExe) + " check --timeout 60 " +
      sh(kTestPlugins + "/broken-hang-step.so") +
      " >/dev/null 2>&1 & p=$!; c=; "
      "for i in $(seq 100); do c=$(pgrep -P $p); [ -n \"$c\" ] && break; "
      "sleep 0.05; done; sleep 0.5; kill -9 $p; sleep 0.5; "
      "if [ -z \"$c\" ]; then echo NOCHILD; "
      "elif [ -e /proc/$c ] && ! grep -q ') Z' /proc/$c/stat; then "
      "echo ALIVE; kill -9 $c; else echo GONE; fi";
  const Result r = run("bash -c " + sh(script));
  INFO(r.out << r.err);
  CHECK(r.out == "GONE\n");
}

TEST_CASE(
    "a vMF sampler refuses an ensemble of fewer than 2 critics at start-up",
    "[cli][train]") {
  TempDir tmp;
  const Result r =
      cli("train --set algorithm.plugin=random --set algorithm.num_critics=1"
          " --set actor_sampler.plugin=vmf-rank --out " +
              sh(tmp / "run"),
          false);
  CHECK(r.code == 2);
  CHECK_THAT(r.err,
             Catch::Contains("actor_sampler 'vmf-rank' could not be created") &&
                 Catch::Contains("at least 2 critics (the algorithm has 1)"));
}

TEST_CASE("the host refuses actions outside the box, naming the algorithm",
          "[cli][faults]") {
  TempDir tmp;
  const std::string cfg = write(tmp, "probe.toml", kProbeConfig);
  SECTION("NaN") {
    const Result r =
        cli("train " + sh(cfg) +
            " --set 'algorithm.bad_action=\"nan\"' --out " + sh(tmp / "nan"));
    CHECK(r.code == 1);
    CHECK_THAT(r.err, Catch::Contains("algorithm 'probe-alg': act returned "
                                      "action[0] = nan (not finite)"));
    CHECK_THAT(slurp(tmp / "nan/log.txt"),
               Catch::Contains("act returned action[0]"));
  }
  SECTION("1e30") {
    const Result r =
        cli("train " + sh(cfg) + " --set algorithm.bad_action=huge --out " +
            sh(tmp / "huge"));
    CHECK(r.code == 1);
    CHECK_THAT(r.err, Catch::Contains("algorithm 'probe-alg': act returned "
                                      "action[0] = ") &&
                          Catch::Contains("outside the action box [-1"));
  }
  SECTION("rounding past the bound is clipped") {
    const Result r =
        cli("train " + sh(cfg) + " --set algorithm.bad_action=rounding --out " +
            sh(tmp / "rounding"));
    CHECK(r.code == 0);
  }
}

TEST_CASE(
    "a configuration that cannot train is refused before the folder "
    "exists",
    "[cli][faults]") {
  TempDir tmp;
  const std::string out = tmp / "run";
  const Result r = cli("train --set run.steps=200 --out " + sh(out), false);
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Catch::Contains("run.warmup_steps = 1000 is not below "
                                    "run.steps = 200"));
  CHECK_FALSE(fs::exists(out));
  const Result w =
      cli("train --set run.steps=300 --set run.warmup_steps=100 "
          "--set replay.capacity=100 --set run.progress=off "
          "--set run.batch_size=128 --out " +
              sh(out),
          false);
  CHECK(w.code == 0);
  CHECK_THAT(slurp(out + "/log.txt"),
             Catch::Contains("warning: the replay holds 100 transitions, "
                             "fewer than run.batch_size = 128"));
}

TEST_CASE("a run's config.toml repeats the run into a new folder",
          "[cli][faults]") {
  TempDir tmp;
  const std::string cfg = write(tmp, "probe.toml", kProbeConfig);
  // probe-env comes from VMFER_PLUGIN_PATH; --out overrides run.out.
  const Result a =
      cli("train " + sh(cfg) + " --set run.out=" + sh(tmp / "ignored") +
          " --out " + sh(tmp / "a"));
  REQUIRE(a.code == 0);
  const std::string text = slurp(tmp / "a/config.toml");
  CHECK_THAT(text, Catch::Contains("out = ''"));
  CHECK_THAT(text, Catch::Contains(kTestPlugins));
  // Without VMFER_PLUGIN_PATH, with the recorded out folder existing.
  const Result b = cli(
      "train " + sh(tmp / "a/config.toml") + " --out " + sh(tmp / "b"), false);
  INFO(b.err);
  REQUIRE(b.code == 0);
  CHECK(slurp(tmp / "a/train.csv").size() > 0);
  const auto ea = vmfer::test::read_csv(tmp / "a/eval.csv");
  const auto eb = vmfer::test::read_csv(tmp / "b/eval.csv");
  CHECK(ea.column("return_mean") == eb.column("return_mean"));
}

TEST_CASE("describe run says where defaults come from", "[cli]") {
  const Result r = cli("describe run", false);
  CHECK(r.code == 0);
  CHECK_THAT(r.out, Catch::Contains("checkpoint_every") &&
                        Catch::Contains("apply to every configuration"));
}

TEST_CASE("describe run shows seed and steps without a maximum", "[cli]") {
  const Result r = cli("describe run", false);
  REQUIRE(r.code == 0);
  // "  seed  int >= 0  0  ...": the type column of each row.
  const auto type_of = [&](const std::string &key) {
    std::istringstream lines(r.out);
    for (std::string line; std::getline(lines, line);) {
      std::istringstream words(line);
      std::string name, type, op, bound;
      if (words >> name >> type >> op >> bound && name == key)
        return type + " " + op + " " + bound;
    }
    return std::string("(no row)");
  };
  CHECK(type_of("seed") == "int >= 0");
  CHECK(type_of("steps") == "int >= 1");
  CHECK(type_of("log_every") == "int >= 1");
  CHECK(type_of("batch_size") == "int in [1,");
}

TEST_CASE(
    "a library that crashes or hangs while it loads is refused and "
    "every command goes on",
    "[cli][faults]") {
  const Result r = cli("plugins");
  CHECK(r.code == 0);
  CHECK_THAT(r.err, Catch::Contains("broken-crash-init.so: crashed with "
                                    "signal 11 (Segmentation fault) in init"));
  CHECK_THAT(r.err,
             Catch::Contains("broken-crash-factory.so: crashed with signal "
                             "11 (Segmentation fault) in get_factory"));
  CHECK_THAT(r.err, Catch::Contains("duplicate-pendulum.so: env 'pendulum' "
                                    "is also offered by") &&
                        Catch::Contains("not loaded"));
  CHECK_THAT(r.out, Catch::Contains("probe-env") && Catch::Contains("td3"));

  // All libraries are probed in one process, each as if alone: one that
  // crashes there only because others ran before it is judged again alone,
  // and loads.
  CHECK_THAT(r.out, Catch::Contains("broken-crash-after-others"));
  CHECK_THAT(r.err, !Catch::Contains("broken-crash-after-others.so:"));

  // A hang ends the probe process; the libraries after it are probed in a
  // new one.
  const Result hang = run("VMFER_LOAD_TIMEOUT=1 VMFER_PLUGIN_PATH=" +
                          sh(kTestPlugins + "/hanging") + ":" +
                          sh(kTestPlugins) + " " + sh(kExe) + " plugins");
  CHECK(hang.code == 0);
  CHECK_THAT(hang.err,
             Catch::Contains("broken-hang-init.so: hung for 1 s in init"));
  CHECK_THAT(hang.err, Catch::Contains("broken-crash-init.so: crashed with "
                                       "signal 11 (Segmentation fault) in "
                                       "init"));
  CHECK_THAT(hang.out, Catch::Contains("probe-env"));

  TempDir tmp;
  const Result t =
      cli("train --set run.steps=1200 --set run.progress=off --out " +
          sh(tmp / "run"));
  CHECK(t.code == 0);
  // Every refusal is in the run's log too.
  CHECK_THAT(
      slurp(tmp / "run/log.txt"),
      Catch::Contains("refused") && Catch::Contains("broken-crash-init.so"));
}

TEST_CASE(
    "a plugin that crashes is named, with its library and call, on "
    "stderr and in log.txt",
    "[cli][faults]") {
  TempDir tmp;
  const Result r =
      cli("train --set env.plugin=broken-crash --set run.progress=off "
          "--out " +
          sh(tmp / "run"));
  CHECK(r.code != 0);
  CHECK(r.code != 1);
  const std::string want = "SIGSEGV in env 'broken-crash' (" + kTestPlugins +
                           "/broken-crash.so), call step";
  CHECK_THAT(r.err, Catch::Contains(want));
  CHECK_THAT(slurp(tmp / "run/log.txt"), Catch::Contains(want));
}

TEST_CASE("a second Ctrl-C ends a run stuck in a plugin call, naming it",
          "[cli][faults]") {
  TempDir tmp;
  const std::string err = tmp / "err";
  // The shell starts vmfer, interrupts it twice while step() hangs.
  const Result r = run(
      "VMFER_PLUGIN_PATH=" + sh(kTestPlugins) + " " + sh(kExe) +
      " train --set env.plugin=broken-hang-step --set run.progress=off --out " +
      sh(tmp / "run") + " 2>" + sh(err) + " & pid=$!; while [ ! -f " +
      sh(tmp / "run/status.toml") + " ]; do sleep 0.05; done; sleep 0.5; " +
      "kill -INT $pid; sleep 0.3; kill -INT $pid; wait $pid; echo code=$?");
  CHECK_THAT(r.out, Catch::Contains("code=130"));
  CHECK_THAT(slurp(err),
             Catch::Contains("second interrupt") &&
                 Catch::Contains("in env 'broken-hang-step' (") &&
                 Catch::Contains("broken-hang-step.so), call step"));
}

TEST_CASE("messages say what is wrong", "[cli][messages]") {
  TempDir tmp;
  const auto err = [&](const std::string &args) {
    return cli("train " + args + " --out " + sh(tmp / "run"), false).err;
  };
  CHECK_THAT(err("--set run=5"), Catch::Contains("'run' is a table; set one "
                                                 "of its keys"));
  CHECK_THAT(err("--set 'run.seed = 1' --set run.steps=100"),
             Catch::Contains("run.warmup_steps = 1000 is not below"));
  CHECK_THAT(err(sh(tmp.path.string())),
             Catch::Contains("is a folder, not a configuration file"));
  CHECK_THAT(err("/dev/null"), Catch::Contains("is not a regular file"));
  CHECK_THAT(err("--set env.plugin=5"),
             Catch::Contains("expected a string, got an integer"));
  CHECK_THAT(err("--set run.steps=99999999999999999999"),
             Catch::Contains("does not fit in a 64-bit integer"));
  CHECK_THAT(err("--set env.plugin=td3"),
             Catch::Contains("'td3' is an algorithm plugin, not an env"));
  CHECK_FALSE(fs::exists(tmp / "run"));
}

TEST_CASE("sweep --jobs 0 is refused, and --help gives the default",
          "[cli][messages]") {
  TempDir tmp;
  const std::string file = write(tmp, "s.sweep.toml", "");
  const Result r = cli("sweep " + sh(file) + " --jobs 0 --dry-run", false);
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Catch::Contains("--jobs") &&
                        Catch::Contains("give at least 1 run at a time"));
  const Result help = cli("sweep --help", false);
  CHECK_THAT(help.out, Catch::Contains("at least 1 (default: the number of "
                                       "cores"));
}

TEST_CASE("an unknown command is named with the closest one",
          "[cli][messages]") {
  const Result r = cli("trian", false);
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Catch::Contains("unknown command 'trian'; did you mean "
                                    "'train'?"));
}
