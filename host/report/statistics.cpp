// The statistics of `vmfer report`.
//
// A run's final performance is the mean of its last N evaluations
// (return_mean, or success_rate for goal tasks); a group reports the mean
// and the sample standard deviation of its runs' final performances. A
// variant's improvement is measured against the same task, algorithm and
// critic sampler with actor_sampler = "same" (docs/experiments.md):
//
//   improvement = 100% * (1 + (variant - baseline) / |baseline|)
//
// = 100% * variant / baseline for a positive baseline, and above 100%
// whenever the variant is better, whatever the sign; "n/a" when the
// baseline's |mean| is at most 1% of the largest |mean| of the task.
//
// The spread over seeds is summarised by a percentile bootstrap of the
// improvement: --resamples times (10000 by default), the variant's and the
// baseline's final performances are each resampled with replacement
// (independently, as many as each has) and the improvement of the two resampled
// means is computed; the 2.5th and 97.5th percentiles give the 95% interval,
// and the share of resamples where the variant's mean is above the baseline's
// is reported beside it. Each group draws from its own generator, seeded from
// its task and variant, so an interval does not change when other runs are
// added. The average over tasks is bootstrapped from the same resamples (the
// mean of the tasks' b-th resampled improvements), when every task in it has
// one.
#include "report/statistics.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

namespace vmfer::host::report {

double mean_of(const std::vector<double> &v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? NAN : s / double(v.size());
}

double sd_of(const std::vector<double> &v) {
  if (v.size() < 2) return NAN;
  const double m = mean_of(v);
  double s = 0;
  for (double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / double(v.size() - 1));
}

double quantile(std::vector<double> values, double p) {
  if (values.empty()) return NAN;
  std::sort(values.begin(), values.end());
  const double at = p * double(values.size() - 1);
  const std::size_t i = std::size_t(at);
  if (i + 1 >= values.size()) return values.back();
  return values[i] + (at - double(i)) * (values[i + 1] - values[i]);
}

uint64_t text_seed(const std::string &text) {
  uint64_t h = 1469598103934665603ull;
  for (unsigned char c : text) h = (h ^ c) * 1099511628211ull;
  return h;
}

double resampled_mean(const std::vector<double> &values, HostRng &rng) {
  const std::size_t n = values.size();
  double sum = 0;
  for (std::size_t i = 0; i < n; ++i)
    sum += values[std::min(n - 1, std::size_t(rng.uniform() * double(n)))];
  return sum / double(n);
}

Curve aggregate(
    const std::vector<std::pair<std::vector<double>, std::vector<double>>>
        &runs,
    bool band) {
  std::map<double, std::vector<double>> at;
  for (const auto &[xs, ys] : runs) {
    std::set<double> seen;
    for (std::size_t i = 0; i < xs.size() && i < ys.size(); ++i)
      if (std::isfinite(xs[i]) && std::isfinite(ys[i]) &&
          seen.insert(xs[i]).second)
        at[xs[i]].push_back(ys[i]);
  }
  Curve c;
  for (const auto &[x, ys] : at) {
    if (ys.size() != runs.size()) {
      c.dropped = true;
      continue;
    }
    const double m = mean_of(ys), s = sd_of(ys);
    c.x.push_back(x);
    c.mean.push_back(m);
    if (band && runs.size() >= 2) {
      c.lo.push_back(m - s);
      c.hi.push_back(m + s);
    }
  }
  return c;
}

namespace {

/// The mean and SD of a group's final performances and its mean wall-clock
/// and CPU time per run.
void summarise(Group &g) {
  std::vector<double> s;
  for (const Scored &r : g.runs) s.push_back(r.score);
  g.mean = mean_of(s);
  g.sd = sd_of(s);
  std::vector<double> wall, cpu;
  for (const Scored &r : g.runs) {
    const auto w = r.run->train.values("wall_time_s");
    const auto c = r.run->train.values("cpu_time_s");
    if (!w.empty() && std::isfinite(w.back())) wall.push_back(w.back());
    if (!c.empty() && std::isfinite(c.back())) cpu.push_back(c.back());
  }
  if (!wall.empty()) g.wall = mean_of(wall);
  if (!cpu.empty()) g.cpu = mean_of(cpu);
}

/// Warnings about what a group pools: a seed more than once, settings
/// that differ between its runs.
void check_pool(const Task &t, const Group &g,
                std::vector<std::string> &warnings) {
  static const std::set<std::string> kIgnored = {
      "run.seed",    "run.out",        "run.progress",
      "run.threads", "env.action_log", "plugin_paths"};
  std::map<int64_t, int> seeds;
  for (const Scored &r : g.runs) ++seeds[r.run->seed];
  const std::string who = t.name + " " + g.variant.label();
  for (const auto &[seed, count] : seeds)
    if (count > 1)
      warnings.push_back(who + ": seed " + std::to_string(seed) +
                         " appears in " + std::to_string(count) +
                         " runs; each counts as one seed");
  // Settings that differ between the pooled runs.
  std::map<std::string, std::set<std::string>> values;
  for (const Scored &r : g.runs)
    for (const auto &[k, v] : r.run->settings)
      if (!kIgnored.count(k)) values[k].insert(v);
  std::vector<std::string> differ;
  for (const auto &[k, vs] : values) {
    std::size_t have = 0;
    for (const Scored &r : g.runs) have += r.run->settings.count(k);
    if (vs.size() > 1 || have != g.runs.size()) differ.push_back(k);
  }
  if (differ.empty()) return;
  std::string list;
  for (std::size_t i = 0; i < differ.size() && i < 8; ++i)
    list += (i ? ", " : "") + differ[i];
  if (differ.size() > 8) list += ", ...";
  warnings.push_back(who + ": the pooled runs differ in " + list +
                     " (they are averaged as seeds of one variant)");
}

/// The bootstrap of g's improvement over base, its interval and the share
/// of resamples in which g is better.
void bootstrap(const Task &t, Group &g, const Group &base, int resamples) {
  std::vector<double> mine, theirs;
  for (const Scored &r : g.runs) mine.push_back(r.score);
  for (const Scored &r : base.runs) theirs.push_back(r.score);
  HostRng rng(text_seed(t.name + "\n" + g.variant.label()));
  g.boot.resize(std::size_t(resamples));
  int better = 0;
  for (double &x : g.boot) {
    const double m = resampled_mean(mine, rng);
    const double b = resampled_mean(theirs, rng);
    x = 100.0 * (1.0 + (m - b) / std::fabs(b));
    better += m > b;
  }
  g.lo = quantile(g.boot, 0.025);
  g.hi = quantile(g.boot, 0.975);
  g.share_better = double(better) / resamples;  // = share above 100%
}

/// g against its baseline in t; scale is the largest |mean| of the task.
void compare(const Task &t, Group &g, double scale, int resamples) {
  if (g.variant.baseline()) {
    g.baseline_mean = g.mean;
    g.improvement = 100;
    g.note = "baseline";
    g.cost = std::isfinite(g.cpu) ? 1.0 : NAN;
    return;
  }
  const Group *base = nullptr;
  for (const Group &b : t.groups)
    if (b.variant == Variant{g.variant.algorithm, g.variant.critic, "same"})
      base = &b;
  if (!base) {
    g.note = "no baseline";
    return;
  }
  g.baseline_mean = base->mean;
  if (base->cpu > 0) g.cost = g.cpu / base->cpu;
  if (!(std::fabs(base->mean) > 0.01 * scale)) {
    g.note = "baseline near 0";
    return;
  }
  g.improvement = 100.0 * (1.0 + (g.mean - base->mean) / std::fabs(base->mean));
  if (g.runs.size() < 2 || base->runs.size() < 2) return;
  bootstrap(t, g, *base, resamples);
}

}  // namespace

void Report::score() {
  for (Task &t : tasks) {
    double scale = 0;
    for (Group &g : t.groups) {
      summarise(g);
      scale = std::max(scale, std::fabs(g.mean));
      check_pool(t, g, warnings);
    }
    for (Group &g : t.groups) compare(t, g, scale, int(opt.resamples));
  }
}

std::vector<Average> averages(const std::vector<Task> &tasks) {
  std::map<Variant, std::vector<std::pair<std::string, const Group *>>> per;
  for (const Task &t : tasks)
    for (const Group &g : t.groups) {
      auto &list = per[g.variant];
      if (std::isfinite(g.improvement)) list.emplace_back(t.name, &g);
    }
  std::vector<Average> out;
  for (const auto &[v, list] : per) {
    Average a;
    a.variant = v;
    std::vector<double> values;
    bool bootstrapped = !list.empty() && !v.baseline();
    for (const auto &[name, g] : list) {
      a.tasks.push_back(name);
      values.push_back(g->improvement);
      bootstrapped = bootstrapped && !g->boot.empty();
    }
    a.mean = mean_of(values);
    if (bootstrapped) {
      const std::size_t resamples = list.front().second->boot.size();
      std::vector<double> boot(resamples, 0.0);
      for (const auto &[name, g] : list)
        for (std::size_t b = 0; b < resamples; ++b)
          boot[b] += g->boot[b] / double(list.size());
      a.lo = quantile(boot, 0.025);
      a.hi = quantile(boot, 0.975);
      a.share_better =
          double(std::count_if(boot.begin(), boot.end(),
                               [](double x) { return x > 100.0; })) /
          double(resamples);
    }
    out.push_back(a);
  }
  return out;
}

}  // namespace vmfer::host::report
