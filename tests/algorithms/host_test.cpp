// The algorithms through the host: two `vmfer train` runs with the same seed
// and one thread write identical evaluation returns and training metrics
// (wall-clock columns aside), and another seed writes other ones.
#include <catch2/catch.hpp>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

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
  char tmpl[] = "/tmp/vmfer-determinism-XXXXXX";
  REQUIRE(mkdtemp(tmpl) != nullptr);
  const std::string dir = std::string(tmpl) + "/run";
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
  std::system(("rm -rf " + std::string(tmpl)).c_str());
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
