// The report's model: the finished runs of each task pooled by variant
// (algorithm, critic sampler, actor sampler), the runs left out and why,
// and Report, the state the steps of `vmfer report` fill in turn:
//
//   collect()       groups.cpp      run folders -> tasks, groups, exclusions
//   score()         statistics.cpp  per group: mean, sd, cost, improvement
//   write_figures() figures.cpp     the SVG files
//   write_csv(), write_markdown(), results_text()   tables.cpp
#pragma once

#include <cmath>
#include <cstddef>
#include <map>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "report/report.hpp"
#include "report/robust.hpp"
#include "report/runs.hpp"

namespace vmfer::host::report {

struct Variant {
  std::string algorithm, critic, actor;
  bool operator<(const Variant &o) const {
    // Baselines first within an algorithm and critic sampler.
    return std::make_tuple(algorithm, critic, actor != "same", actor) <
           std::make_tuple(o.algorithm, o.critic, o.actor != "same", o.actor);
  }
  bool operator==(const Variant &o) const {
    return algorithm == o.algorithm && critic == o.critic && actor == o.actor;
  }
  bool baseline() const { return actor == "same"; }
  std::string label() const {
    return algorithm + " / " + critic + " / " + actor;
  }
};

struct Scored {
  const Run *run;
  double score;
  std::size_t used;  ///< evaluations averaged
};

struct Group {
  std::string task;
  Variant variant;
  std::vector<Scored> runs;  ///< sorted by seed
  double mean = NAN, sd = NAN;
  double baseline_mean = NAN;
  double improvement = NAN;  ///< percent
  std::string note;          ///< "baseline", "no baseline", "baseline near 0"
  /// Bootstrap of the improvement (percent, in draw order; empty when the
  /// variant or its baseline has fewer than 2 seeds), its 95% interval and
  /// the share of resamples in which the variant is better.
  std::vector<double> boot;
  double lo = NAN, hi = NAN, share_better = NAN;
  /// Mean wall-clock and CPU seconds per run (train.csv's last row; NaN
  /// when no run has them), and the CPU time over the baseline's.
  double wall = NAN, cpu = NAN, cost = NAN;
  /// The interquartile mean of the runs' final performance and, against the
  /// baseline, the probability that a run of this variant scores above a
  /// run of the baseline, each with its 95% bootstrap interval
  /// (aggregate.cpp; P is NaN for a baseline and without one).
  robust::Interval iqm{NAN, NAN, NAN}, p_better{NAN, NAN, NAN};
};

struct Task {
  std::string name;
  bool goal = false;
  std::vector<Group> groups;  ///< sorted by variant
  std::string curves_file, vmf_file, actions_file;
};

/// A variant over every task where it has a usable baseline, on
/// baseline-normalised scores (1 + (score - b) / |b|, b the baseline's mean
/// final performance on the task): their IQM, and P(run > baseline run)
/// averaged over the tasks, with 95% stratified bootstrap intervals.
struct Aggregate {
  Variant variant;
  std::vector<std::string> tasks;
  std::size_t runs = 0;
  robust::TaskScores normalised;  ///< per task in `tasks`, the runs
  robust::Interval iqm{NAN, NAN, NAN}, p_better{NAN, NAN, NAN};
};

struct Excluded {
  std::string dir, state, detail;
};

/// The eval.csv column a task is scored by, and its name in the text.
inline const char *metric_column(bool goal) {
  return goal ? "success_rate" : "return_mean";
}
inline const char *metric_name(bool goal) {
  return goal ? "success rate" : "return";
}

struct Report {
  const ReportOptions &opt;
  std::vector<Run> runs;
  std::vector<Task> tasks;
  std::vector<Aggregate> aggregates;  ///< in variant order (aggregate())
  std::vector<Excluded> excluded;
  std::vector<std::string> warnings;
  std::vector<std::string> figures;        ///< file names written, in order
  std::vector<std::string> profile_files;  ///< the performance profiles
  std::map<Variant, std::string> colors;
  std::set<std::string> used_names;

  explicit Report(const ReportOptions &o) : opt(o) {}

  /// Runs pooled into tasks and groups (the runs of every task pooled by
  /// variant and sorted by seed); the rest listed in `excluded`.
  void collect();
  /// The statistics of every group (statistics.cpp).
  void score();
  /// The IQM and probability of improvement of every group, and the
  /// aggregates over tasks (aggregate.cpp).
  void aggregate();
  /// The SVG figures of every task (figures.cpp).
  void write_figures();
  /// The tables as markdown or as plain text (tables.cpp).
  std::string results_text(bool md) const;
  void write_csv(const std::string &file) const;
  void write_markdown(const std::string &file) const;

  /// The number of runs pooled in all groups.
  std::size_t pooled() const;
};

}  // namespace vmfer::host::report
