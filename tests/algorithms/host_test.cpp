// The algorithms through the host: two `vmfer train` runs with the same seed
// and one thread write identical evaluation returns and training metrics
// (wall-clock columns aside), and another seed writes other ones; the host
// refuses a count of critic updates per step that an algorithm's schedule
// does not fit.
#include <catch2/catch.hpp>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#include "../support/process.hpp"

namespace {

// The columns of a CSV file whose names do not mention time or speed.
std::vector<std::string> timeless_columns(const std::string &path) {
  std::ifstream in(path);
  REQUIRE(in.good());
  std::vector<std::string> out;
  std::string line;
  std::vector<bool> keep;
  bool header = true;
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::string cell, row;
    for (std::size_t c = 0; std::getline(ss, cell, ','); ++c) {
      if (header) {
        keep.push_back(cell.find("time") == std::string::npos &&
                       cell.find("per_s") == std::string::npos);
      }
      if (c < keep.size() && keep[c]) row += cell + ",";
    }
    header = false;
    out.push_back(row);
  }
  return out;
}

struct Run {
  std::vector<std::string> eval, train;
};

Run train(const std::string &algorithm, int seed) {
  const vmfer::test::TempDir tmp;  // removed even when a REQUIRE fails
  const std::string dir = tmp / "run";
  const std::string cmd =
      std::string(VMFER_EXE) + " train --set env.plugin=pendulum" +
      " --set algorithm.plugin=" + algorithm +
      " --set algorithm.hidden=64,64 --set critic_sampler.plugin=uniform" +
      " --set actor_sampler.plugin=same --set run.threads=1" +
      " --set run.seed=" + std::to_string(seed) +
      " --set run.steps=500 --set run.warmup_steps=400" +
      " --set run.batch_size=64 --set run.eval_every=250" +
      " --set run.eval_episodes=2 --set run.log_every=100 --out " + dir +
      " > " + dir + ".log 2>&1";
  INFO(cmd);
  REQUIRE(std::system(cmd.c_str()) == 0);
  Run r{timeless_columns(dir + "/eval.csv"),
        timeless_columns(dir + "/train.csv")};
  return r;
}

}  // namespace

TEST_CASE("the same seed gives identical runs through the host",
          "[algorithms][host]") {
  for (const char *algorithm : {"td3", "sac", "redq"}) {
    INFO(algorithm);
    const Run a = train(algorithm, 3), b = train(algorithm, 3);
    REQUIRE(a.train.size() >= 3);
    CHECK(a.eval == b.eval);
    CHECK(a.train == b.train);
    const Run c = train(algorithm, 4);
    CHECK(a.train != c.train);
  }
}

namespace {

// `vmfer train` of a short pendulum run of the algorithm with the options.
vmfer::test::Result short_run(const std::string &algorithm,
                              const std::string &options) {
  const vmfer::test::TempDir tmp;
  return vmfer::test::run(
      std::string(VMFER_EXE) + " train --set env.plugin=pendulum" +
      " --set algorithm.plugin=" + algorithm +
      " --set algorithm.hidden=32,32 --set critic_sampler.plugin=uniform" +
      " --set actor_sampler.plugin=same --set run.threads=1" +
      " --set run.steps=210 --set run.warmup_steps=200" +
      " --set run.batch_size=32 --set run.eval_every=0" +
      " --set run.eval_episodes=1 --set run.checkpoint_every=0" +
      " --set run.progress=off " + options + " --out " + tmp / "run");
}

}  // namespace

// REDQ schedules its actor by counting its critic updates, one actor update
// per G of them, which is once per environment step only when the host runs
// the G critic updates per step the algorithm reports: another
// run.updates_per_step would change its actor's rate without a word (with 1,
// a run did 1501 critic and 75 actor updates).
TEST_CASE("redq refuses a run.updates_per_step other than its own G",
          "[algorithms][host][redq]") {
  for (const char *ups : {"1", "5"}) {
    INFO("run.updates_per_step = " << ups);
    const auto r =
        short_run("redq", std::string("--set run.updates_per_step=") + ups);
    INFO(r.err);
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Catch::Contains(std::string("run.updates_per_step = ") +
                                      ups + " does not fit algorithm 'redq'"));
    CHECK_THAT(r.err, Catch::Contains("made for 20 critic updates per "
                                      "environment step"));
    CHECK_THAT(r.err, Catch::Contains("update_ratio") ||
                          Catch::Contains("vmfer describe redq"));
  }
  // Its own count, given or left to the algorithm, and another G set through
  // the algorithm's own parameter, train.
  for (const char *options :
       {"--set run.updates_per_step=20", "--set run.updates_per_step=0",
        "--set algorithm.update_ratio=5 --set run.updates_per_step=5",
        "--set algorithm.update_ratio=5"}) {
    INFO(options);
    const auto r = short_run("redq", options);
    INFO(r.err);
    CHECK(r.code == 0);
  }
  // An algorithm made for one critic update per step counts its schedule in
  // critic updates by design (TD3's policy delay): any count is its own.
  const auto td3 = short_run("td3", "--set run.updates_per_step=3");
  INFO(td3.err);
  CHECK(td3.code == 0);
}
