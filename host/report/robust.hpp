// Aggregate statistics for claims that rest on a few seeds, after Agarwal et
// al., "Deep Reinforcement Learning at the Edge of the Statistical
// Precipice" (NeurIPS 2021) and their rliable library:
//
//   iqm(x)         the interquartile mean: the mean of the middle half of
//                  the scores (the lowest and highest floor(n/4) left out,
//                  as scipy.stats.trim_mean(x, 0.25) does)
//   P(X > Y)       the probability of improvement: per task the chance that
//                  a run of X scores above a run of Y (ties count a half;
//                  the Mann-Whitney U statistic over n_X n_Y), averaged over
//                  the tasks
//   profile(tau)   the performance profile: the fraction of all runs (every
//                  task pooled) whose score is above tau
//
// Scores are grouped by task (TaskScores: one vector of run scores per
// task). Intervals are percentile intervals of a stratified bootstrap: each
// resample draws, within every task independently, as many runs as the task
// has, with replacement, and for P(X > Y) the runs of X and of Y
// independently. Resampling is seeded (HostRng), so a report is
// reproducible; the number of resamples is the caller's.
//
// Pure functions over plain vectors: nothing here reads files or knows a
// run folder, so they are tested against hand-computed values.
#pragma once

#include <cstdint>
#include <vector>

namespace vmfer::host::robust {

/// Run scores per task: scores[t] are the runs of task t.
using TaskScores = std::vector<std::vector<double>>;

/// A point estimate and its percentile bootstrap interval.
struct Interval {
  double point = 0, lo = 0, hi = 0;
};

/// The interquartile mean of values (empty: 0). Pools nothing: the caller
/// flattens tasks when it wants the IQM over every run of every task.
double iqm(std::vector<double> values);

/// The IQM of every run of every task pooled.
double iqm(const TaskScores &scores);

/// P(X > Y) averaged over the tasks; x and y have the same number of tasks,
/// each with at least one run.
double probability_of_improvement(const TaskScores &x, const TaskScores &y);

/// The fraction of all runs (tasks pooled) with a score above each tau.
std::vector<double> performance_profile(const TaskScores &scores,
                                        const std::vector<double> &taus);

/// The pooled IQM with a `level` (e.g. 0.95) stratified bootstrap interval
/// from `resamples` resamples.
Interval iqm_interval(const TaskScores &scores, int resamples, uint64_t seed,
                      double level = 0.95);

/// P(X > Y) with its stratified bootstrap interval (X and Y resampled
/// independently, task by task).
Interval improvement_interval(const TaskScores &x, const TaskScores &y,
                              int resamples, uint64_t seed,
                              double level = 0.95);

/// The performance profile at each tau with a pointwise bootstrap band.
std::vector<Interval> profile_intervals(const TaskScores &scores,
                                        const std::vector<double> &taus,
                                        int resamples, uint64_t seed,
                                        double level = 0.95);

}  // namespace vmfer::host::robust
