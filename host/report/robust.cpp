#include "report/robust.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>

#include "core/seeds.hpp"

namespace vmfer::host::robust {

namespace {

/// The q-quantile (0..1) of sorted values, linearly interpolated between the
/// two nearest order statistics (NumPy's default percentile method).
double quantile(const std::vector<double> &sorted, double q) {
  if (sorted.empty()) return 0;
  const double at = q * double(sorted.size() - 1);
  const std::size_t below = std::size_t(std::floor(at));
  const std::size_t above = std::min(below + 1, sorted.size() - 1);
  const double frac = at - double(below);
  return sorted[below] + frac * (sorted[above] - sorted[below]);
}

Interval percentile_interval(double point, std::vector<double> draws,
                             double level) {
  std::sort(draws.begin(), draws.end());
  const double tail = (1 - level) / 2;
  return {point, quantile(draws, tail), quantile(draws, 1 - tail)};
}

/// One stratified resample: every task's runs drawn with replacement, as
/// many as the task has.
TaskScores resample(const TaskScores &scores, HostRng &rng) {
  TaskScores out(scores.size());
  for (std::size_t t = 0; t < scores.size(); ++t) {
    const std::vector<double> &runs = scores[t];
    const std::size_t n = runs.size();
    out[t].resize(n);
    for (std::size_t i = 0; i < n; ++i)
      out[t][i] = runs[std::min(n - 1, std::size_t(rng.uniform() * double(n)))];
  }
  return out;
}

/// P(x_i > y_j) over every pair of one task's runs, ties counting a half.
double pair_probability(const std::vector<double> &x,
                        const std::vector<double> &y) {
  double wins = 0;
  for (double a : x)
    for (double b : y) wins += a > b ? 1.0 : (a == b ? 0.5 : 0.0);
  return wins / (double(x.size()) * double(y.size()));
}

}  // namespace

double iqm(std::vector<double> values) {
  if (values.empty()) return 0;
  std::sort(values.begin(), values.end());
  const std::size_t cut = values.size() / 4;  // floor(0.25 n), as trim_mean
  double sum = 0;
  for (std::size_t i = cut; i < values.size() - cut; ++i) sum += values[i];
  return sum / double(values.size() - 2 * cut);
}

double iqm(const TaskScores &scores) {
  std::vector<double> all;
  for (const auto &runs : scores)
    all.insert(all.end(), runs.begin(), runs.end());
  return iqm(std::move(all));
}

double probability_of_improvement(const TaskScores &x, const TaskScores &y) {
  if (x.empty()) return 0;
  double sum = 0;
  for (std::size_t t = 0; t < x.size(); ++t)
    sum += pair_probability(x[t], y[t]);
  return sum / double(x.size());
}

std::vector<double> performance_profile(const TaskScores &scores,
                                        const std::vector<double> &taus) {
  std::vector<double> out;
  std::size_t n = 0;
  for (const auto &runs : scores) n += runs.size();
  for (double tau : taus) {
    std::size_t above = 0;
    for (const auto &runs : scores)
      for (double s : runs) above += s > tau;
    out.push_back(n ? double(above) / double(n) : 0.0);
  }
  return out;
}

Interval iqm_interval(const TaskScores &scores, int resamples, uint64_t seed,
                      double level) {
  HostRng rng(seed);
  std::vector<double> draws;
  draws.reserve(std::size_t(std::max(resamples, 0)));
  for (int r = 0; r < resamples; ++r)
    draws.push_back(iqm(resample(scores, rng)));
  return percentile_interval(iqm(scores), std::move(draws), level);
}

Interval improvement_interval(const TaskScores &x, const TaskScores &y,
                              int resamples, uint64_t seed, double level) {
  HostRng rng(seed);
  std::vector<double> draws;
  draws.reserve(std::size_t(std::max(resamples, 0)));
  for (int r = 0; r < resamples; ++r) {
    const TaskScores rx = resample(x, rng);
    const TaskScores ry = resample(y, rng);
    draws.push_back(probability_of_improvement(rx, ry));
  }
  return percentile_interval(probability_of_improvement(x, y), std::move(draws),
                             level);
}

std::vector<Interval> profile_intervals(const TaskScores &scores,
                                        const std::vector<double> &taus,
                                        int resamples, uint64_t seed,
                                        double level) {
  HostRng rng(seed);
  std::vector<std::vector<double>> draws(taus.size());
  for (int r = 0; r < resamples; ++r) {
    const std::vector<double> p =
        performance_profile(resample(scores, rng), taus);
    for (std::size_t k = 0; k < taus.size(); ++k) draws[k].push_back(p[k]);
  }
  const std::vector<double> point = performance_profile(scores, taus);
  std::vector<Interval> out;
  for (std::size_t k = 0; k < taus.size(); ++k)
    out.push_back(percentile_interval(point[k], std::move(draws[k]), level));
  return out;
}

}  // namespace vmfer::host::robust
