#include "check/training.hpp"

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>

namespace vmfer::host::check {

namespace {

/// The [run] table of every short training run: pendulum-sized and quick.
const char *const kTrainingRun = R"([run]
seed = 1
steps = 600
warmup_steps = 200
eval_every = 300
eval_episodes = 1
log_every = 300
checkpoint_every = 0
batch_size = 32
updates_per_step = 1
progress = "off"
)";

/// The [run] table of an algorithm made for G > 1 critic updates per
/// step: G updates per step (the algorithm's own) over 400 / G steps after
/// the same warm-up, two evaluations.
std::string training_run_at(uint32_t g) {
  const uint32_t steps = 200 + (400 + g - 1) / g;
  return "[run]\nseed = 1\nsteps = " + std::to_string(steps) +
         "\nwarmup_steps = 200\neval_every = " +
         std::to_string((steps + 1) / 2) +
         "\neval_episodes = 1\nlog_every = " + std::to_string((steps + 1) / 2) +
         "\ncheckpoint_every = 0\nbatch_size = 32\nupdates_per_step = "
         "0\nprogress = \"off\"\n";
}

/// Time limit of a short training run, in seconds.
constexpr double kTrainingSeconds = 60;

/// Whether every return_mean of an eval.csv is finite, with at least one row;
/// "" when so, else what is wrong.
std::string eval_problem(const std::string &path) {
  std::ifstream in(path);
  std::string line;
  if (!in || !std::getline(in, line)) return "the run wrote no eval.csv";
  auto split = [](const std::string &l) {
    std::vector<std::string> f;
    std::size_t start = 0;
    for (;;) {
      const std::size_t comma = l.find(',', start);
      f.push_back(l.substr(start, comma - start));
      if (comma == std::string::npos) return f;
      start = comma + 1;
    }
  };
  const auto header = split(line);
  std::size_t col = 0;
  while (col < header.size() && header[col] != "return_mean") ++col;
  if (col == header.size()) return "eval.csv has no return_mean column";
  int rows = 0;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    const auto f = split(line);
    const std::string cell = col < f.size() ? f[col] : "";
    char *end = nullptr;
    const double v = std::strtod(cell.c_str(), &end);
    if (cell.empty() || *end != '\0' || !std::isfinite(v))
      return "eval.csv row " + std::to_string(rows + 1) + " has return_mean '" +
             cell + "'";
    ++rows;
  }
  return rows ? "" : "eval.csv has no evaluation";
}

/// Whether `vmfer train` would load the plugin from the library under
/// check; Skip or a failure when not.
void expect_loaded(HostRunner &host, const Plugin &p) {
  const auto &plugins = host.plugins();
  const std::string key = std::string(kind_name(p.kind)) + " " + p.id;
  const auto mine = plugins.find(key);
  if (mine == plugins.end() || mine->second != host.library()) {
    const std::string &why = host.refusal();
    if (why.find("which comes first") != std::string::npos ||
        (why.empty() && mine != plugins.end()))
      throw Skip(
          "another library offers the same id first, so vmfer "
          "train would not use this one");
    throw std::runtime_error("vmfer train does not load the library: " +
                             (why.empty() ? std::string("(no reason)") : why));
  }
}

}  // namespace

std::string training_run(uint32_t critic_updates_per_step) {
  return critic_updates_per_step > 1 ? training_run_at(critic_updates_per_step)
                                     : kTrainingRun;
}

void check_training(Suite &suite, const std::string &who, HostRunner &host,
                    const Plugin &p, const TrainingPlanner &plan) {
  suite.run(who + "a short training run ends with a finite evaluation", [&] {
    expect_loaded(host, p);
    const auto &plugins = host.plugins();
    const TrainingPlan tp = plan(plugins);
    for (const std::string &need : tp.needs)
      if (!plugins.count(need))
        throw Skip("needs the built-in " + need.substr(0, need.find(' ')) +
                   " '" + need.substr(need.find(' ') + 1) +
                   "', which is not installed");
    TempFolder tmp;
    const std::string config = tmp.path() + "/config.toml",
                      run = tmp.path() + "/run";
    std::ofstream(config) << (tp.run.empty() ? training_run(1) : tp.run)
                          << tp.config;
    const HostRunner::Result r =
        host.run({"train", config, "--out", run}, tmp.path(), kTrainingSeconds);
    if (r.timed_out)
      throw std::runtime_error("vmfer train did not finish within " +
                               std::to_string(int(kTrainingSeconds)) + " s");
    if (r.signal)
      throw std::runtime_error("vmfer train died of signal " +
                               std::to_string(r.signal) + " (" +
                               strsignal(r.signal) + "): " + tail(r.err));
    EXPECT(r.code == 0, "vmfer train exited with code " +
                            std::to_string(r.code) + ": " + tail(r.err));
    const std::string bad = eval_problem(run + "/eval.csv");
    EXPECT(bad.empty(), bad);
  });
}

/// "[section]\nplugin = \"id\"\n".
std::string part(const std::string &section, const std::string &id) {
  return "[" + section + "]\nplugin = \"" + id + "\"\n";
}

}  // namespace vmfer::host::check
