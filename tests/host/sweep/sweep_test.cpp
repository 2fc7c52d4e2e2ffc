// `vmfer sweep` on one machine: the sweep file, the crossed runs and their
// names, worker processes, skipping finished runs, failures, interruption
// and resumption, and errors naming file, line and key.
#include <catch2/catch.hpp>

#include <algorithm>
#include <filesystem>
#include <set>
#include <string>

#include <toml++/toml.h>

#include "sweep_support.hpp"

using namespace vmfer::test;
using namespace vmfer::test::sweep;
namespace fs = std::filesystem;

namespace {

/// 2 samplers x 2 seeds of the built-in default (TD3 on the pendulum).
std::string four_runs(const TempDir &tmp, int steps = 300) {
  return write(tmp / "four.sweep.toml",
               "out = " + std::string("\"") + (tmp / "out") + "\"\n" +
                   tiny_set(steps) +
                   "[grid]\n"
                   "\"actor_sampler.plugin\" = [\"same\", \"vmf-rank\"]\n"
                   "\"run.seed\" = [0, 1]\n");
}

const std::vector<std::string> kFourNames = {"same_s0", "same_s1",
                                             "vmf-rank_s0", "vmf-rank_s1"};

std::size_t count(const std::string &text, const std::string &word) {
  std::size_t n = 0;
  for (std::size_t at = text.find(word); at != std::string::npos;
       at = text.find(word, at + 1))
    ++n;
  return n;
}

}  // namespace

TEST_CASE("a dry run lists the crossed runs with folders and overrides",
          "[sweep]") {
  TempDir tmp;
  write(tmp / "base.toml",
        "[env]\nplugin = \"pendulum\"\n[algorithm]\nplugin = \"td3\"\n");
  SECTION("a grid and named variants, crossed in file order") {
    const std::string f =
        write(tmp / "s.toml",
              "base = \"base.toml\"\n" + tiny_set(300) +
                  "[grid]\n"
                  "\"run.seed\" = [0, 1]\n"
                  "[variants.sampler]\n"
                  "baseline = {}\n"
                  "rank = { \"actor_sampler.plugin\" = \"vmf-rank\", "
                  "actor_sampler = { batches_per_actor_update = 2 } }\n");
    const Result r =
        run_vmfer("sweep " + sh(f) + " --dry-run --out " + sh(tmp / "out"));
    INFO(r.err);
    REQUIRE(r.code == 0);
    // Outermost axis first; names from the values; one line per run.
    const std::vector<std::string> names = {"s0_baseline", "s0_rank",
                                            "s1_baseline", "s1_rank"};
    std::size_t at = 0;
    for (const std::string &n : names) {
      const std::size_t line = r.out.find("\n" + n + " ", at);
      INFO(n);
      REQUIRE(line != std::string::npos);
      at = line + 1;
    }
    CHECK_THAT(r.out, Catch::Contains("4 runs: 4 new"));
    CHECK_THAT(r.out, Catch::Contains(tmp / "out/s1_rank"));
    CHECK_THAT(
        r.out,
        Catch::Contains("--set run.seed=1 --set actor_sampler.plugin=vmf-rank "
                        "--set actor_sampler.batches_per_actor_update=2"));
    CHECK_THAT(r.out, Catch::Contains("every run: --set run.steps=300"));
    CHECK_THAT(r.out, Catch::Contains(tmp / "base.toml"));
    CHECK_FALSE(fs::exists(tmp / "out"));
  }
  SECTION("an axis of configuration files, named by their stems") {
    write(tmp / "other.toml",
          "[env]\nplugin = \"pendulum\"\n[algorithm]\nplugin = \"random\"\n");
    const std::string f = write(tmp / "s.toml",
                                "[grid]\n"
                                "\"env.max_torque\" = [1.0, 2.5]\n"
                                "base = [\"base.toml\", \"other.toml\"]\n");
    const Result r =
        run_vmfer("sweep " + sh(f) + " --dry-run --out " + sh(tmp / "out"));
    INFO(r.err);
    REQUIRE(r.code == 0);
    for (const char *n : {"max_torque=1.0_base ", "max_torque=1.0_other ",
                          "max_torque=2.5_base ", "max_torque=2.5_other "})
      CHECK_THAT(r.out, Catch::Contains(std::string("\n") + n));
    CHECK_THAT(r.out, Catch::Contains(tmp / "other.toml") &&
                          Catch::Contains("--set env.max_torque=2.5"));
  }
}

TEST_CASE("a sweep runs every run with --jobs 2 and the next one skips them",
          "[sweep]") {
  TempDir tmp;
  const std::string f = four_runs(tmp);
  const Result r = run_vmfer("sweep " + sh(f) + " --jobs 2");
  INFO(r.err);
  REQUIRE(r.code == 0);
  CHECK_THAT(r.err, Catch::Contains("4 runs: 4 finished"));
  CHECK_THAT(r.err, Catch::Contains("2 runs at a time"));
  for (const std::string &n : kFourNames) {
    INFO(n);
    const std::string dir = tmp / ("out/" + n);
    CHECK(state_of(dir) == "finished");
    CHECK(steps_of(dir + "/train.csv").back() == 300);
    CHECK(attempts(tmp / ("out/logs/" + n + ".log")).size() == 1);
    // Each run got its values, one thread and plain progress.
    const toml::table cfg = toml::parse_file(dir + "/config.toml");
    CHECK(cfg["run"]["seed"].value<int64_t>() == (n.back() == '1' ? 1 : 0));
    CHECK(cfg["actor_sampler"]["plugin"].value<std::string>() ==
          n.substr(0, n.rfind('_')));
    CHECK(cfg["run"]["threads"].value<int64_t>() == 1);
    CHECK(cfg["run"]["progress"].value<std::string>() == "plain");
  }
  const std::string train_before = slurp(tmp / "out/same_s0/train.csv");

  const Result again = run_vmfer("sweep " + sh(f) + " --jobs 2");
  INFO(again.err);
  CHECK(again.code == 0);
  CHECK_THAT(again.err, Catch::Contains("4 finished before (skipped)"));
  CHECK(count(again.err, "started") == 0);
  CHECK(attempts(tmp / "out/logs/same_s0.log").size() == 1);
  CHECK(slurp(tmp / "out/same_s0/train.csv") == train_before);
  // The report is asked for in both sweeps, over the finished runs.
  CHECK_THAT(again.err, Catch::Contains("report of 4 runs"));
}

TEST_CASE("{run_dir} in an override is each run's own folder", "[sweep]") {
  TempDir tmp;
  const std::string f =
      write(tmp / "shoot.sweep.toml",
            "out = \"" + (tmp / "out") + "\"\n" +
                "set = [\"env.plugin=shooting\", \"algorithm.plugin=td3\", "
                "\"algorithm.hidden=16,16\", \"actor_sampler.plugin=same\", "
                "\"run.steps=150\", \"run.warmup_steps=50\", "
                "\"run.batch_size=16\", \"run.eval_every=50\", "
                "\"run.eval_episodes=2\", "
                "\"env.action_log={run_dir}/actions.csv\"]\n"
                "[grid]\n\"run.seed\" = [0, 1]\n");
  const Result r = run_vmfer("sweep " + sh(f) + " --jobs 2");
  INFO(r.err);
  REQUIRE(r.code == 0);
  for (const char *n : {"s0", "s1"}) {
    INFO(n);
    const std::string dir = tmp / (std::string("out/") + n);
    const toml::table cfg = toml::parse_file(dir + "/config.toml");
    CHECK(cfg["env"]["action_log"].value<std::string>() ==
          fs::absolute(dir + "/actions.csv").lexically_normal().string());
    // The header, 150 training steps, 3 evaluations of 2 episodes.
    const std::string log = slurp(dir + "/actions.csv");
    CHECK(count(log, "\n") == 1 + 150 + 3 * 2);
  }
  // Each run has its own log, so the report draws both paths.
  CHECK_THAT(r.err, Catch::Contains("report of 2 runs"));
  CHECK(fs::exists(tmp / "out/report/actions-shooting.svg"));
}

TEST_CASE("a failed run shows the end of its log and the others still finish",
          "[sweep]") {
  TempDir tmp;
  // broken-nan-obs (a test plugin) fails at run time, at its second step.
  const std::string f = write(
      tmp / "s.toml", "out = \"" + (tmp / "out") + "\"\n" + tiny_set(300) +
                          "[grid]\n"
                          "\"env.plugin\" = [\"broken-nan-obs\", \"pendulum\", "
                          "\"probe-env\"]\n"
                          "\"algorithm.plugin\" = [\"random\"]\n");
  const Result r = run_vmfer("sweep " + sh(f) + " --jobs 2");
  INFO(r.err);
  CHECK(r.code == 1);
  CHECK_THAT(r.err,
             Catch::Contains("FAILED broken-nan-obs_random (exit 1)") &&
                 Catch::Contains("returned a non-finite observation[0]"));
  CHECK_THAT(r.err, Catch::Contains("3 runs: 2 finished, 1 failed"));
  CHECK(state_of(tmp / "out/pendulum_random") == "finished");
  CHECK(state_of(tmp / "out/probe-env_random") == "finished");

  // Again: the failed run (no checkpoint) is moved aside and run afresh,
  // the finished ones are skipped.
  const Result again = run_vmfer("sweep " + sh(f) + " --jobs 2");
  INFO(again.err);
  CHECK(again.code == 1);
  CHECK_THAT(again.err, Catch::Contains("2 finished before (skipped)"));
  CHECK(fs::exists(tmp / "out/broken-nan-obs_random.failed-1/config.toml"));
  CHECK(attempts(tmp / "out/logs/broken-nan-obs_random.log").size() == 2);
  CHECK(attempts(tmp / "out/logs/pendulum_random.log").size() == 1);
}

TEST_CASE("an interrupted sweep exits 130 and the next one resumes its runs",
          "[sweep]") {
  TempDir tmp;
  const int steps = 3000;
  const std::string f = write(tmp / "s.toml", "out = \"" + (tmp / "out") +
                                                  "\"\n" + tiny_set(steps) +
                                                  "[grid]\n"
                                                  "\"run.seed\" = [0, 1, 2]\n");
  Background sweep(env() + sh(kExe) + " sweep " + sh(f) + " --jobs 2",
                   tmp.path.string());
  // Both slots are busy and both runs have written a row.
  REQUIRE(eventually(
      [&] {
        return !steps_of(tmp / "out/s0/train.csv").empty() &&
               !steps_of(tmp / "out/s1/train.csv").empty();
      },
      30));
  // One sweep per folder at a time.
  const Result second = run_vmfer("sweep " + sh(f));
  CHECK(second.code == 2);
  CHECK_THAT(second.err, Catch::Contains("another vmfer sweep is running"));

  kill(sweep.pid, SIGINT);
  const int code = sweep.wait();
  const std::string err = slurp(sweep.err);
  INFO(err);
  REQUIRE(code == 130);
  CHECK_THAT(err, Catch::Contains("interrupted s0") &&
                      Catch::Contains("interrupted s1") &&
                      Catch::Contains("1 not started"));
  CHECK(state_of(tmp / "out/s0") == "interrupted");
  CHECK(fs::exists(tmp / "out/s0/checkpoint.vmfer"));
  CHECK_FALSE(fs::exists(tmp / "out/s2"));

  const Result again = run_vmfer("sweep " + sh(f) + " --jobs 2");
  INFO(again.err);
  REQUIRE(again.code == 0);
  CHECK_THAT(again.err, Catch::Contains("1 new, 2 to resume"));
  CHECK_THAT(again.err, Catch::Contains("started s0 (resuming at step"));
  for (const char *n : {"s0", "s1", "s2"}) {
    INFO(n);
    const std::string dir = tmp / (std::string("out/") + n);
    CHECK(state_of(dir) == "finished");
    const std::vector<long> rows = steps_of(dir + "/train.csv");
    REQUIRE_FALSE(rows.empty());
    CHECK(rows.back() == steps);
    // Resumed, not restarted: no row twice, no folder moved aside.
    CHECK(std::set<long>(rows.begin(), rows.end()).size() == rows.size());
    CHECK(std::is_sorted(rows.begin(), rows.end()));
    CHECK_FALSE(fs::exists(dir + ".failed-1"));
  }
  CHECK(attempts(tmp / "out/logs/s0.log").size() == 2);
  CHECK(attempts(tmp / "out/logs/s2.log").size() == 1);
}

TEST_CASE("a run folder of another configuration is refused before any run",
          "[sweep]") {
  TempDir tmp;
  const std::string out = tmp / "out";
  const auto sweep_file = [&](int steps) {
    return write(tmp / "s.toml", "out = \"" + out + "\"\n" + tiny_set(steps) +
                                     "[grid]\n\"run.seed\" = [0]\n");
  };
  REQUIRE(run_vmfer("sweep " + sh(sweep_file(200))).code == 0);
  const Result r = run_vmfer("sweep " + sh(sweep_file(250)));
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Catch::Contains(out + "/s0 holds a run of another "
                                          "configuration ([run] steps: 250 "
                                          "in the sweep, 200 in the folder)"));
  CHECK(attempts(out + "/logs/s0.log").size() == 1);
}

TEST_CASE("a run folder written with a value's older form is the same run",
          "[sweep]") {
  // Hidden sizes were once written hidden = "32,32"; a folder of that time
  // is the same configuration as hidden = [32, 32] and is skipped.
  TempDir tmp;
  const std::string out = tmp / "out";
  const std::string sweep =
      write(tmp / "s.toml", "out = \"" + out + "\"\n" + tiny_set(200) +
                                "[grid]\n\"run.seed\" = [0]\n");
  REQUIRE(run_vmfer("sweep " + sh(sweep)).code == 0);
  const std::string config_path = out + "/s0/config.toml";
  std::string config = slurp(config_path);
  const auto at = config.find("hidden = [");
  REQUIRE(at != std::string::npos);
  const auto end = config.find(']', at);
  std::string list = config.substr(at + 10, end - at - 10);
  list.erase(std::remove(list.begin(), list.end(), ' '), list.end());
  config.replace(at, end + 1 - at, "hidden = '" + list + "'");
  write(config_path, config);
  const Result r = run_vmfer("sweep " + sh(sweep));
  INFO(r.err);
  CHECK(r.code == 0);
  CHECK(attempts(out + "/logs/s0.log").size() == 1);
}

TEST_CASE("a bad sweep file is refused with file, line and key", "[sweep]") {
  TempDir tmp;
  const std::string f = tmp / "bad.toml";
  const auto refused = [&](const std::string &text) {
    write(f, text);
    const Result r = run_vmfer("sweep " + sh(f) + " --out " + sh(tmp / "out"));
    CHECK(r.code == 2);
    CHECK_FALSE(fs::exists(tmp / "out"));
    return r.err;
  };
  SECTION("an unknown key") {
    CHECK_THAT(refused("grdi = 1\n"),
               Catch::Contains(f + ":1:1: unknown sweep key 'grdi'; did you "
                                   "mean 'grid'?"));
  }
  SECTION("TOML syntax") {
    CHECK_THAT(
        refused("[grid]\n\"run.seed\" = [0, 1\n"),
        Catch::Contains(f + ":2:") && Catch::Contains("TOML syntax error"));
  }
  SECTION("an axis that is not a list") {
    CHECK_THAT(refused("[grid]\n\"run.seed\" = 3\n"),
               Catch::Contains(f + ":2:1: [grid] 'run.seed': expected a list "
                                   "of values"));
  }
  SECTION("an unknown plugin, at its value") {
    CHECK_THAT(
        refused("[grid]\n\"env.plugin\" = [\"pendulum\", \"pendulun\"]\n"),
        Catch::Contains(f + ":2:29: --set env.plugin=pendulun: [env] unknown "
                            "env plugin 'pendulun'") &&
            Catch::Contains("did you mean 'pendulum'?") &&
            Catch::Contains("1 of 2 runs have configuration errors"));
  }
  SECTION("an unknown key of a table, in set") {
    CHECK_THAT(refused("set = [\"run.steps=100\", \"run.stepz=100\"]\n"),
               Catch::Contains(f + ":1:25: --set run.stepz=100: [run] unknown "
                                   "key 'stepz' for the host; did you mean "
                                   "'steps'?"));
  }
  SECTION("a value out of range, in a variant") {
    CHECK_THAT(refused("[variants.torque]\n"
                       "weak = { \"env.max_torque\" = -1.0 }\n"),
               Catch::Contains(f + ":2:29: --set env.max_torque=-1.0: [env] "
                                   "max_torque: expected float >= 1e-06"));
  }
  SECTION("a key set twice") {
    CHECK_THAT(refused("set = [\"run.seed=1\"]\n[grid]\n\"run.seed\" = [0]\n"),
               Catch::Contains(f + ":3:1: 'run.seed' is already set at " + f +
                               ":1:8"));
  }
  SECTION("the run folder is the sweep's to choose") {
    CHECK_THAT(
        refused("[grid]\n\"run.out\" = [\"x\"]\n"),
        Catch::Contains(f + ":2:1: [grid] 'run.out': the sweep chooses"));
  }
  SECTION("a missing base configuration") {
    CHECK_THAT(refused("base = \"nowhere.toml\"\n"),
               Catch::Contains(f + ":1:8: base: no configuration file"));
  }
  SECTION("two values that would name runs alike") {
    CHECK_THAT(refused("[grid]\n\"env.plugin\" = [\"a b\", \"a-b\"]\n"),
               Catch::Contains("which name runs alike ('a-b')"));
  }
  SECTION("a variant named . or .. or hidden, and why") {
    const std::string up =
        refused("[variants.method]\n\"..\" = { \"run.seed\" = 1 }\n");
    CHECK_THAT(up, Catch::Contains(f + ":2:1: [variants.method] '..': ") &&
                       Catch::Contains("'..' is the folder above the sweep "
                                       "folder: the run would be written "
                                       "outside the sweep folder"));
    CHECK_THAT(up, !Catch::Contains("letters, digits"));
    CHECK_THAT(refused("[variants.method]\n\".\" = {}\n"),
               Catch::Contains("'.' is the sweep folder itself"));
    CHECK_THAT(refused("[variants.method]\n\".x\" = {}\n"),
               Catch::Contains("one starting with '.' would be a hidden "
                               "folder"));
    CHECK_THAT(refused("[variants.method]\n\"a/b\" = {}\n"),
               Catch::Contains("'a/b': a variant name is part of folder "
                               "names: letters, digits and . _ + = - only"));
  }
}

TEST_CASE("a run whose process exits 0 without finishing counts as failed",
          "[sweep]") {
  TempDir tmp;
  // quitter-env (a test plugin) ends the process with status 0 at its
  // 150th step: with exit(0), or with _exit(0), which no handler of the
  // host sees; status.toml is left "running" either way.
  const std::string f = write(
      tmp / "s.toml", "out = \"" + (tmp / "out") + "\"\n" + tiny_set(300) +
                          "[grid]\n"
                          "\"env.plugin\" = [\"quitter-env\"]\n"
                          "\"env.how\" = [\"exit\", \"_exit\"]\n"
                          "\"algorithm.plugin\" = [\"random\"]\n"
                          "[variants.at]\n"
                          "mid = { \"env.exit_at\" = 150 }\n");
  const Result r = run_vmfer("sweep " + sh(f) + " --jobs 2");
  INFO(r.err);
  CHECK(r.code == 1);
  CHECK_THAT(r.err, Catch::Contains("2 runs: 0 finished, 2 failed"));
  // _exit(0): exit code 0, and the status file says why it failed.
  CHECK_THAT(r.err,
             Catch::Contains("FAILED quitter-env__exit_random_mid (exit 0, "
                             "but status.toml says 'running'") &&
                 Catch::Contains("the run did not finish) after"));
  CHECK_THAT(r.err, Catch::Contains("failed: quitter-env__exit_random_mid "
                                    "(exit 0, but status.toml says "
                                    "'running'"));
  CHECK_THAT(r.err, Catch::Contains("FAILED quitter-env_exit_random_mid ("));
  CHECK(state_of(tmp / "out/quitter-env__exit_random_mid") == "running");
  // Not reported as finished runs.
  CHECK_THAT(r.err, !Catch::Contains("writing the report"));
}

TEST_CASE("the example sweeps in configs/ resolve", "[sweep][configs]") {
  TempDir tmp;
  const std::string src = VMFER_SOURCE_DIR;
  const Result r = run_vmfer(
      "sweep " + sh(src + "/configs/sweeps/pendulum-samplers.sweep.toml") +
      " --dry-run --out " + sh(tmp / "out"));
  INFO(r.err);
  CHECK(r.code == 0);
  CHECK_THAT(r.out, Catch::Contains("9 runs: 9 new"));
#ifdef VMFER_TEST_TABLE1
  // The paper's Table 1: 6 tasks x 9 configurations x 5 seeds.
  const Result t =
      run_vmfer("sweep " + sh(src + "/configs/paper/table1.sweep.toml") +
                " --dry-run --out " + sh(tmp / "table1"));
  INFO(t.err);
  CHECK(t.code == 0);
  CHECK_THAT(t.out, Catch::Contains("270 runs: 270 new"));
  for (const char *n :
       {"\nhopper_td3-uniform_s0 ", "\nhumanoid_sac-per-vmf-uncertainty_s4 ",
        "\nswimmer_sac-vmf-rank_s2 "})
    CHECK_THAT(t.out, Catch::Contains(n));
#endif
}
