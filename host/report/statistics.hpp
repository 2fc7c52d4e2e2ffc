// The numbers of `vmfer report`: means and spreads over seeds, the
// improvement over the baseline and its bootstrap, the average over tasks,
// and the mean curve of a group (statistics.cpp says how each is made).
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "core/seeds.hpp"
#include "report/groups.hpp"

namespace vmfer::host::report {

/// The mean of v (NaN when empty).
double mean_of(const std::vector<double> &v);

/// Sample standard deviation (divides by n - 1); NaN for fewer than 2.
double sd_of(const std::vector<double> &v);

/// The p-quantile (0..1) of values, linearly interpolated between order
/// statistics (R's type 7).
double quantile(std::vector<double> values, double p);

/// FNV-1a of a text: a generator seed that depends on the text alone.
uint64_t text_seed(const std::string &text);

/// The mean of values.size() draws with replacement from values.
double resampled_mean(const std::vector<double> &values, HostRng &rng);

/// Mean and sample SD over runs at the x values every run has.
struct Curve {
  std::vector<double> x, mean, lo, hi;
  bool dropped = false;  ///< some x were not in every run
};

/// The curve of runs given as (x, y) columns; with band, mean -/+ one SD
/// when there are 2 or more runs.
Curve aggregate(
    const std::vector<std::pair<std::vector<double>, std::vector<double>>>
        &runs,
    bool band);

/// Per variant: the mean improvement over the tasks that have one.
struct Average {
  Variant variant;
  double mean = NAN;
  std::vector<std::string> tasks;
  /// Bootstrap interval of the mean, when every task in it has one.
  double lo = NAN, hi = NAN, share_better = NAN;
};

/// Every variant's average over the tasks, in variant order.
std::vector<Average> averages(const std::vector<Task> &tasks);

}  // namespace vmfer::host::report
