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

/// The most points a curve of a figure keeps per column of its x range
/// (Decimator): two, of kCurveColumns columns, more than a figure's pixels.
inline constexpr std::size_t kCurveColumns = 640;

/// The points of a curve, given in x order, cut down to what a figure can
/// show: kept whole up to 2 * columns points; beyond that, [lo, hi] of x is
/// cut into `columns` equal columns and each keeps two points, those of its
/// lowest and of its highest mean (in x order), both with the column's
/// lowest lo and highest hi as their band. A spike stays in the figure
/// however long the run, and the points kept do not grow with it.
class Decimator {
 public:
  Decimator(double lo, double hi, std::size_t columns);
  void add(double x, double mean, double lo, double hi);
  /// The points kept, into c (lo and hi only when `band`).
  void finish(Curve &c, bool band);

 private:
  struct Point {
    double x, mean, lo, hi;
  };
  void add_to_column(const Point &p);
  void close_column();

  double lo_, hi_;
  std::size_t columns_;
  std::vector<Point> all_, out_;
  bool bucketed_ = false;
  long column_ = -1;
  Point min_{}, max_{};
  double band_lo_ = 0, band_hi_ = 0;
};

/// The curves of runs, one per column of `ys`, read again from the runs'
/// CSV files (eval.csv or train.csv, whose steps read_run found rising) one
/// row at a time, all files side by side: the mean over runs (with band,
/// -/+ one SD when there are 2 or more) at each step where every run has a
/// finite value, decimated (Decimator). A file that cannot be read again
/// adds its error to `problems`.
std::vector<Curve> merged_curves(const std::vector<const CsvSummary *> &runs,
                                 const std::vector<std::string> &ys, bool band,
                                 std::vector<std::string> &problems);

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
