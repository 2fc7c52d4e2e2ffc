// `vmfer sweep` under mpirun: the ranks share the runs, each run runs once.
// (ctest label "mpi"; mpirun as root needs --allow-run-as-root, and two
// ranks on a small machine --oversubscribe.)
#include <catch2/catch.hpp>

#include <filesystem>
#include <string>

#include "sweep_support.hpp"

using namespace vmfer::test;
using namespace vmfer::test::sweep;

namespace {

Result mpirun(int ranks, const std::string &args) {
  return run(env() + sh(VMFER_MPIEXEC) + " -np " + std::to_string(ranks) +
             " --oversubscribe --allow-run-as-root " + sh(kExe) + " " + args);
}

}  // namespace

TEST_CASE("under mpirun every run of the sweep runs exactly once", "[sweep]") {
  TempDir tmp;
  const std::string f = write(
      tmp / "s.toml", "out = \"" + (tmp / "out") + "\"\n" + tiny_set(300) +
                          "[grid]\n"
                          "\"actor_sampler.plugin\" = [\"same\", "
                          "\"vmf-rank\"]\n"
                          "\"run.seed\" = [0, 1, 2]\n");
  const Result r = mpirun(2, "sweep " + sh(f));
  INFO(r.err);
  REQUIRE(r.code == 0);
  CHECK_THAT(r.err, Catch::Contains("2 MPI ranks, 1 run at a time each"));
  CHECK_THAT(r.err, Catch::Contains("6 runs: 6 finished"));
  int on_rank[2] = {0, 0};
  for (const char *sampler : {"same", "vmf-rank"})
    for (int seed = 0; seed < 3; ++seed) {
      const std::string name =
          std::string(sampler) + "_s" + std::to_string(seed);
      INFO(name);
      CHECK(state_of(tmp / ("out/" + name)) == "finished");
      CHECK(steps_of(tmp / ("out/" + name + "/train.csv")).back() == 300);
      // One attempt, by one rank.
      const auto heads = attempts(tmp / ("out/logs/" + name + ".log"));
      REQUIRE(heads.size() == 1);
      for (int rank = 0; rank < 2; ++rank)
        if (heads[0].find("(rank " + std::to_string(rank) + ")") !=
            std::string::npos)
          ++on_rank[rank];
    }
  CHECK(on_rank[0] + on_rank[1] == 6);
  CHECK(on_rank[0] > 0);  // rank 0 runs its share while it coordinates
  CHECK(on_rank[1] > 0);

  // Again under mpirun: nothing left to run.
  const Result again = mpirun(2, "sweep " + sh(f));
  INFO(again.err);
  CHECK(again.code == 0);
  CHECK_THAT(again.err, Catch::Contains("6 finished before (skipped)"));
  CHECK(attempts(tmp / "out/logs/same_s0.log").size() == 1);
}
