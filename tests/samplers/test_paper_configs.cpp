// The configs of the paper's experiments (configs/paper/, and the reference
// code's critic setting td3-per-reference) run through the
// host with the samplers: a tiny budget per config (400 steps, a replay of
// 300 slots so the ring overwrites and generations matter), then checks of
// the resolved config and of the sampler diagnostics in train.csv.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

namespace fs = std::filesystem;

namespace {

std::string read(const fs::path &p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::vector<std::string> split(const std::string &line, char sep) {
  std::vector<std::string> out;
  std::string cell;
  std::stringstream ss(line);
  while (std::getline(ss, cell, sep)) out.push_back(cell);
  return out;
}

/// The columns of a CSV file: name -> values of every row.
std::map<std::string, std::vector<double>> read_csv(const fs::path &p) {
  std::ifstream in(p);
  std::string line;
  std::map<std::string, std::vector<double>> cols;
  if (!std::getline(in, line)) return cols;
  const auto names = split(line, ',');
  while (std::getline(in, line)) {
    const auto cells = split(line, ',');
    for (std::size_t i = 0; i < names.size() && i < cells.size(); ++i)
      if (!cells[i].empty())
        cols[names[i]].push_back(std::atof(cells[i].c_str()));
  }
  return cols;
}

}  // namespace

TEST_CASE("every configs/paper config trains briefly with its samplers",
          "[samplers][configs]") {
  const std::string name = GENERATE(
      "td3-uniform", "td3-vmf-rank", "td3-vmf-uncertainty", "sac-uniform",
      "sac-vmf-rank", "sac-vmf-uncertainty", "sac-per", "sac-per-vmf-rank",
      "sac-per-vmf-uncertainty", "td3-per-reference");
  INFO(name);
  const fs::path cfg =
      fs::path(VMFER_SOURCE_DIR) / "configs" / "paper" / (name + ".toml");
  REQUIRE(fs::exists(cfg));
  const fs::path out = fs::temp_directory_path() /
                       ("vmfer-paper-" + name + "-" + std::to_string(getpid()));
  fs::remove_all(out);
  const std::string cmd =
      std::string(VMFER_EXE) + " train " + cfg.string() +
      " --set run.steps=400 --set run.warmup_steps=200 --set run.batch_size=32"
      " --set run.eval_every=0 --set run.eval_episodes=1 --set "
      "run.log_every=100 --set replay.capacity=300 --set run.progress=off"
      " --out " +
      out.string() + " > " + (out.string() + ".log") + " 2>&1";
  const int rc = std::system(cmd.c_str());
  INFO("log: " << read(out.string() + ".log"));
  REQUIRE(rc == 0);

  const std::string resolved = read(out / "config.toml");
  const bool unc = name.find("vmf-uncertainty") != std::string::npos;
  const bool rank = name.find("vmf-rank") != std::string::npos;
  const bool reference = name == "td3-per-reference";
  const bool per = name.rfind("sac-per", 0) == 0 || reference;
  if (unc)
    CHECK(resolved.find("batches_per_actor_update = 10") != std::string::npos);

  const auto csv = read_csv(out / "train.csv");
  REQUIRE(!csv.empty());
  auto finite_column = [&](const std::string &col) {
    INFO("column " << col);
    const auto it = csv.find(col);
    REQUIRE(it != csv.end());
    REQUIRE(!it->second.empty());
    for (double v : it->second) CHECK(std::isfinite(v));
    return it->second;
  };
  if (unc || rank) {
    const auto r = finite_column("actor_sampler/r_mean");
    for (double v : r) CHECK((v >= 0.0 && v <= 1.0));
    const auto p = finite_column("actor_sampler/priority_mean");
    // K = 2: p = exp((1 + cos theta) / 2) lies in [1, e].
    for (double v : p) CHECK((v >= 1.0 - 1e-6 && v <= std::exp(1.0) + 1e-6));
    const auto ess = finite_column("actor_sampler/ess_frac");
    for (double v : ess) CHECK((v > 0.0 && v <= 1.0 + 1e-9));
    finite_column("actor_sampler/kappa_mean");
  }
  if (reference) {
    // The reference code's PER: new transitions at 1e-8.
    CHECK(resolved.find("initial_priority = 1e-08") != std::string::npos);
    CHECK(csv.count("critic_sampler/priority_max") == 1);
  }
  if (per) {
    const auto ess = finite_column("critic_sampler/ess_frac");
    for (double v : ess) CHECK((v > 0.0 && v <= 1.0 + 1e-9));
    // beta_anneal = false: beta stays at beta0 = 0.6.
    for (double v : finite_column("critic_sampler/beta"))
      CHECK(v == Approx(0.6));
  }
  fs::remove_all(out);
  fs::remove(out.string() + ".log");
}
