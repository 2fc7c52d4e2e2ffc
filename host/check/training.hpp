// check/training.hpp -- the last check of every kind: a short `vmfer train`
// run in a child process with the library under check.
#pragma once

#include <functional>
#include <map>
#include <string>
#include <vector>

#include "check/host_runner.hpp"
#include "check/suite.hpp"

namespace vmfer::host::check {

/// A short training run: the configuration (TOML) and the other plugins it
/// needs ("kind id"), which must be installed.
struct TrainingPlan {
  std::string config;
  std::vector<std::string> needs;
  /// The [run] table; "" for training_run(1).
  std::string run = "";
};

/// The [run] table of a short training run, pendulum-sized and quick, for
/// an algorithm made for the given critic updates per environment step:
/// about 400 critic updates after the warm-up whatever the ratio (the host
/// refuses another ratio than the designed one when that is above 1).
std::string training_run(uint32_t critic_updates_per_step);

/// The plan of a run, from the plugins ("kind id" -> library) it sees.
using TrainingPlanner =
    std::function<TrainingPlan(const std::map<std::string, std::string> &)>;

/// Trains with `vmfer train` in a child process (the plan comes from the
/// plugins such a run sees) and expects exit 0 and a finite evaluation.
void check_training(Suite &suite, const std::string &who, HostRunner &host,
                    const Plugin &p, const TrainingPlanner &plan);

/// "[section]\nplugin = \"id\"\n".
std::string part(const std::string &section, const std::string &id);

}  // namespace vmfer::host::check
