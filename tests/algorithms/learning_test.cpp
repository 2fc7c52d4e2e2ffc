// Learning tests: td3 and sac trained on the pendulum through the host
// (`vmfer train` with --set overrides), seeded, reading the run's eval.csv.
// Each must reach a mean evaluation return above -250 in one of its last two
// evaluations of a 10k-step run, after starting far below it; a broken
// gradient, target or optimiser step (actor_lr, critic_lr or discount 0)
// leaves the return near the random policy's (about -1200 to -1600).
//
// The networks are 64-64: a tenth of the default's cost, and the pendulum
// needs no more. Of seeds 1-24, every td3 run ends between -190 and -100;
// of seeds 1-16, every sac run has one of its last two evaluations between
// -184 and -115 (sac seed 3 dips to -460 at the very end).
#include <catch2/catch.hpp>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "../support/process.hpp"

namespace {

struct Eval {
  long step;
  double return_mean;
};

// Column step and return_mean of DIR/eval.csv, located by the header.
std::vector<Eval> read_eval(const std::string &dir) {
  std::ifstream in(dir + "/eval.csv");
  REQUIRE(in.good());
  std::string line;
  std::getline(in, line);
  std::vector<std::string> header;
  {
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) header.push_back(cell);
  }
  int step_col = -1, ret_col = -1;
  for (int i = 0; i < int(header.size()); ++i) {
    if (header[i] == "step") step_col = i;
    if (header[i] == "return_mean") ret_col = i;
  }
  REQUIRE(step_col >= 0);
  REQUIRE(ret_col >= 0);
  std::vector<Eval> rows;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) cells.push_back(cell);
    if (int(cells.size()) <= std::max(step_col, ret_col)) continue;
    rows.push_back({std::stol(cells[step_col]), std::stod(cells[ret_col])});
  }
  return rows;
}

std::vector<Eval> train(const std::string &algorithm, long steps,
                        long eval_every) {
  const vmfer::test::TempDir tmp;  // removed even when a REQUIRE fails
  const std::string dir = tmp / "run";
  const std::string cmd =
      std::string(VMFER_EXE) + " train --set env.plugin=pendulum" +
      " --set algorithm.plugin=" + algorithm +
      " --set critic_sampler.plugin=uniform --set actor_sampler.plugin=same" +
      " --set run.seed=1 --set run.threads=1" +
      " --set run.steps=" + std::to_string(steps) +
      " --set run.warmup_steps=1000 --set run.batch_size=256" +
      " --set run.eval_every=" + std::to_string(eval_every) +
      " --set run.eval_episodes=10 --set \"algorithm.hidden=[64,64]\"" +
      " --out " + dir + " > " + dir + ".log 2>&1";
  INFO(cmd);
  REQUIRE(std::system(cmd.c_str()) == 0);
  return read_eval(dir);
}

void check_learned(const std::vector<Eval> &rows, long steps) {
  REQUIRE(rows.size() >= 2);
  std::string curve;
  for (const Eval &e : rows)
    curve +=
        std::to_string(e.step) + ": " + std::to_string(e.return_mean) + "\n";
  INFO("evaluation returns\n" << curve);
  CHECK(rows.back().step == steps);
  CHECK(rows.front().return_mean < -700.0);  // it starts far from solved
  // and ends near solved
  const double last_two =
      std::max(rows[rows.size() - 2].return_mean, rows.back().return_mean);
  CHECK(last_two > -250.0);
}

}  // namespace

TEST_CASE("td3 learns the pendulum within 10k steps", "[learning][td3]") {
  const auto rows = train("td3", 10000, 2000);
  check_learned(rows, 10000);
}

TEST_CASE("sac learns the pendulum within 10k steps", "[learning][sac]") {
  const auto rows = train("sac", 10000, 2000);
  check_learned(rows, 10000);
}
