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
#include <memory>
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

Decimator::Decimator(double lo, double hi, std::size_t columns)
    : lo_(lo), hi_(hi), columns_(std::max<std::size_t>(columns, 1)) {}

void Decimator::add(double x, double mean, double lo, double hi) {
  const Point p{x, mean, lo, hi};
  if (bucketed_) return add_to_column(p);
  all_.push_back(p);
  if (all_.size() <= 2 * columns_) return;
  bucketed_ = true;
  for (const Point &q : all_) add_to_column(q);
  all_.clear();
  all_.shrink_to_fit();
}

void Decimator::add_to_column(const Point &p) {
  double at = hi_ > lo_ ? (p.x - lo_) / (hi_ - lo_) : 0.0;
  if (!(at >= 0)) at = 0;  // NaN too
  const long column =
      long(std::min(at * double(columns_), double(columns_ - 1)));
  if (column != column_) {
    close_column();
    column_ = column;
    min_ = max_ = p;
    band_lo_ = p.lo, band_hi_ = p.hi;
    return;
  }
  if (p.mean < min_.mean) min_ = p;
  if (p.mean > max_.mean) max_ = p;
  band_lo_ = std::fmin(band_lo_, p.lo);
  band_hi_ = std::fmax(band_hi_, p.hi);
}

void Decimator::close_column() {
  if (column_ < 0) return;
  Point a = min_, b = max_;
  if (b.x < a.x) std::swap(a, b);
  a.lo = b.lo = band_lo_;
  a.hi = b.hi = band_hi_;
  out_.push_back(a);
  if (b.x != a.x) out_.push_back(b);
}

void Decimator::finish(Curve &c, bool band) {
  if (bucketed_) {
    close_column();
    column_ = -1;
  } else {
    out_.swap(all_);
  }
  for (const Point &p : out_) {
    c.x.push_back(p.x);
    c.mean.push_back(p.mean);
    if (band) {
      c.lo.push_back(p.lo);
      c.hi.push_back(p.hi);
    }
  }
  out_.clear();
}

namespace {

/// One run's file in merged_curves(): its reader at the current row.
struct Source {
  std::unique_ptr<CsvReader> reader;
  int step = -1;
  std::vector<int> columns;  ///< of the ys (-1: missing)
  bool live = false;
};

void advance(Source &s, std::vector<std::string> &problems) {
  try {
    s.live = s.reader->next();
    // A file changed since read_run checked it: a step that is no number
    // would never be the smallest, so the file ends here.
    if (s.live && !std::isfinite(s.reader->row()[std::size_t(s.step)])) {
      problems.push_back(s.reader->path() + ":" +
                         std::to_string(s.reader->line()) +
                         ": step is not a number");
      s.live = false;
    }
  } catch (const CsvError &e) {
    problems.push_back(e.what());
    s.live = false;
  }
}

}  // namespace

std::vector<Curve> merged_curves(const std::vector<const CsvSummary *> &runs,
                                 const std::vector<std::string> &ys, bool band,
                                 std::vector<std::string> &problems) {
  std::vector<Curve> curves(ys.size());
  const std::size_t n = runs.size();
  if (n == 0) return curves;
  double lo = INFINITY, hi = -INFINITY;
  std::vector<Source> sources(n);
  for (std::size_t i = 0; i < n; ++i) {
    lo = std::min(lo, runs[i]->first_step);
    hi = std::max(hi, runs[i]->last_step);
    Source &s = sources[i];
    try {
      s.reader = std::make_unique<CsvReader>(runs[i]->path);
    } catch (const CsvError &e) {
      problems.push_back(e.what());
      continue;
    }
    s.step = s.reader->column("step");
    for (const std::string &y : ys) s.columns.push_back(s.reader->column(y));
    if (s.step >= 0) advance(s, problems);
  }
  std::vector<Decimator> kept(ys.size(), Decimator(lo, hi, kCurveColumns));
  const bool with_band = band && n >= 2;
  std::vector<double> values;
  for (;;) {
    double x = INFINITY;
    for (const Source &s : sources)
      if (s.live) x = std::min(x, s.reader->row()[std::size_t(s.step)]);
    if (!(x < INFINITY)) break;
    for (std::size_t k = 0; k < ys.size(); ++k) {
      values.clear();
      for (const Source &s : sources) {
        if (!s.live || s.reader->row()[std::size_t(s.step)] != x) continue;
        const int c = s.columns[k];
        const double v = c < 0 ? NAN : s.reader->row()[std::size_t(c)];
        if (std::isfinite(v)) values.push_back(v);
      }
      if (values.size() == n) {
        const double m = mean_of(values), sd = sd_of(values);
        kept[k].add(x, m, m - sd, m + sd);
      } else if (!values.empty()) {
        curves[k].dropped = true;
      }
    }
    for (Source &s : sources)
      if (s.live && s.reader->row()[std::size_t(s.step)] == x)
        advance(s, problems);
  }
  for (std::size_t k = 0; k < ys.size(); ++k)
    kept[k].finish(curves[k], with_band);
  return curves;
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
    const auto w = r.run->train.last("wall_time_s", 1);
    const auto c = r.run->train.last("cpu_time_s", 1);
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
