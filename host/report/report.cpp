// `vmfer report`: the paper's Table 1 and learning curves from run folders.
//
// Runs are grouped by task (env.plugin) and variant (algorithm.plugin,
// critic_sampler.plugin, actor_sampler.plugin); seeds are pooled. A run's
// final performance is the mean of its last N evaluations (return_mean, or
// success_rate for goal tasks); a group reports the mean and the sample
// standard deviation of its runs' final performances. A variant's
// improvement is measured against the same task, algorithm and critic
// sampler with actor_sampler = "same" (docs/experiments.md):
//
//   improvement = 100% * (1 + (variant - baseline) / |baseline|)
//
// = 100% * variant / baseline for a positive baseline, and above 100%
// whenever the variant is better, whatever the sign; "n/a" when the
// baseline's |mean| is at most 1% of the largest |mean| of the task.
//
// The spread over seeds is summarised by a percentile bootstrap of the
// improvement: kResamples times, the variant's and the baseline's final
// performances are each resampled with replacement (independently, as many
// as each has) and the improvement of the two resampled means is computed;
// the 2.5th and 97.5th percentiles give the 95% interval, and the share of
// resamples where the variant's mean is above the baseline's is reported
// beside it. Each group draws from its own generator, seeded from its task
// and variant, so an interval does not change when other runs are added.
// The average over tasks is bootstrapped from the same resamples (the mean
// of the tasks' b-th resampled improvements), when every task in it has one.
#include "report/report.hpp"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <tuple>

#include "core/errors.hpp"
#include "core/seeds.hpp"
#include "report/report_runs.hpp"
#include "report/report_svg.hpp"

namespace vmfer::host {

namespace fs = std::filesystem;
using report::Csv;
using report::Run;
using report::State;

namespace {

// --- numbers and text -----------------------------------------------------

std::string printf_text(const char *f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

std::string exact(double v) {
  return std::isfinite(v) ? printf_text("%.10g", v) : std::string();
}

/// Decimals that show about four significant digits of v.
int decimals_for(double v) {
  if (!std::isfinite(v) || v == 0) return 2;
  return std::clamp(3 - int(std::floor(std::log10(std::fabs(v)))), 0, 6);
}

std::string fixed(double v, int decimals) {
  if (!std::isfinite(v)) return "n/a";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

double mean_of(const std::vector<double> &v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? NAN : s / double(v.size());
}

/// Sample standard deviation (divides by n - 1); NaN for fewer than 2.
double sd_of(const std::vector<double> &v) {
  if (v.size() < 2) return NAN;
  const double m = mean_of(v);
  double s = 0;
  for (double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / double(v.size() - 1));
}

constexpr int kResamples = 10000;

/// The p-quantile (0..1) of values, linearly interpolated between order
/// statistics (R's type 7).
double quantile(std::vector<double> values, double p) {
  if (values.empty()) return NAN;
  std::sort(values.begin(), values.end());
  const double at = p * double(values.size() - 1);
  const std::size_t i = std::size_t(at);
  if (i + 1 >= values.size()) return values.back();
  return values[i] + (at - double(i)) * (values[i + 1] - values[i]);
}

/// FNV-1a of a text: a generator seed that depends on the text alone.
uint64_t text_seed(const std::string &text) {
  uint64_t h = 1469598103934665603ull;
  for (unsigned char c : text) h = (h ^ c) * 1099511628211ull;
  return h;
}

/// The mean of values.size() draws with replacement from values.
double resampled_mean(const std::vector<double> &values, HostRng &rng) {
  const std::size_t n = values.size();
  double sum = 0;
  for (std::size_t i = 0; i < n; ++i)
    sum += values[std::min(n - 1, std::size_t(rng.uniform() * double(n)))];
  return sum / double(n);
}

std::string csv_field(const std::string &s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

std::string md_cell(const std::string &s) {
  std::string out;
  for (char c : s) {
    if (c == '|' || c == '\\' || c == '*' || c == '_' || c == '`' || c == '<' ||
        c == '[' || c == ']')
      out += '\\';
    out += (c == '\n' || c == '\r') ? ' ' : c;
  }
  return out;
}

std::string shell_word(const std::string &s) {
  if (!s.empty() &&
      s.find_first_not_of("abcdefghijklmnopqrstuvwxyz"
                          "ABCDEFGHIJKLMNOPQRSTUVWXYZ"
                          "0123456789_-./=:,+@%") == std::string::npos)
    return s;
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

/// A file-name part: letters, digits, '.', '-', '_' (others become '_').
std::string file_part(const std::string &s) {
  std::string out;
  for (char c : s)
    out += (std::isalnum(static_cast<unsigned char>(c)) || c == '-' ||
            c == '.' || c == '_')
               ? c
               : '_';
  if (out.empty() || out[0] == '.') out = "_" + out;
  return out;
}

struct Table {
  std::vector<std::string> head;
  std::vector<bool> right;  ///< right-aligned columns
  std::vector<std::vector<std::string>> rows;
};

std::size_t display_width(const std::string &s) {
  std::size_t n = 0;
  for (unsigned char c : s)
    if ((c & 0xC0) != 0x80) ++n;
  return n;
}

std::string plain(const Table &t) {
  std::vector<std::size_t> w(t.head.size());
  for (std::size_t c = 0; c < t.head.size(); ++c) {
    w[c] = display_width(t.head[c]);
    for (const auto &r : t.rows) w[c] = std::max(w[c], display_width(r[c]));
  }
  auto line = [&](const std::vector<std::string> &cells) {
    std::string out = "  ";
    for (std::size_t c = 0; c < cells.size(); ++c) {
      const std::string pad(w[c] - display_width(cells[c]), ' ');
      const bool last = c + 1 == cells.size();
      out += c < t.right.size() && t.right[c] ? pad + cells[c]
                                              : cells[c] + (last ? "" : pad);
      if (!last) out += "  ";
    }
    return out + "\n";
  };
  std::string out = line(t.head);
  for (const auto &r : t.rows) out += line(r);
  return out;
}

std::string markdown(const Table &t) {
  std::string out = "|";
  for (const auto &h : t.head) out += " " + md_cell(h) + " |";
  out += "\n|";
  for (std::size_t c = 0; c < t.head.size(); ++c)
    out += c < t.right.size() && t.right[c] ? "---:|" : "---|";
  out += "\n";
  for (const auto &r : t.rows) {
    out += "|";
    for (const auto &cell : r) out += " " + md_cell(cell) + " |";
    out += "\n";
  }
  return out;
}

// --- groups
// -------------------------------------------------------------------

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
};

struct Task {
  std::string name;
  bool goal = false;
  std::vector<Group> groups;  ///< sorted by variant
  std::string curves_file, vmf_file, actions_file;
};

struct Excluded {
  std::string dir, state, detail;
};

const char *metric_column(bool goal) {
  return goal ? "success_rate" : "return_mean";
}
const char *metric_name(bool goal) { return goal ? "success rate" : "return"; }

/// Mean and sample SD over runs at the x values every run has.
struct Curve {
  std::vector<double> x, mean, lo, hi;
  bool dropped = false;  ///< some x were not in every run
};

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

const std::vector<std::string> &palette() {
  // Okabe-Ito, without yellow (too light on white), then a few more.
  static const std::vector<std::string> p = {
      "#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00",
      "#56B4E9", "#000000", "#8C564B", "#7F7F7F", "#BCBD22"};
  return p;
}

struct Report {
  const ReportOptions &opt;
  std::vector<Run> runs;
  std::vector<Task> tasks;
  std::vector<Excluded> excluded;
  std::vector<std::string> warnings;
  std::vector<std::string> figures;  ///< file names written, in order
  std::map<Variant, std::string> colors;
  std::set<std::string> used_names;

  explicit Report(const ReportOptions &o) : opt(o) {}

  std::string unique_name(const std::string &stem) {
    std::string name = stem + ".svg";
    for (int i = 2; !used_names.insert(name).second; ++i)
      name = stem + "-" + std::to_string(i) + ".svg";
    return name;
  }

  void collect();
  void score();
  void write_figures();
  void curves_figure(Task &t);
  void vmf_figure(Task &t);
  void actions_figure(Task &t);
  std::string results_text(bool md) const;
  void write_csv(const fs::path &file) const;
  void write_markdown(const fs::path &file) const;
  void save(const std::string &name, const std::string &svg_text);
  std::string command() const;
};

void Report::collect() {
  for (const std::string &dir : report::find_run_folders(opt.inputs))
    runs.push_back(report::read_run(dir));

  // Pooled candidates by task; the task is a goal task when any of its
  // finished runs has success rates.
  std::map<std::string, std::vector<const Run *>> by_task;
  for (const Run &r : runs) {
    if (r.state != State::Finished) {
      excluded.push_back({r.dir, report::state_name(r.state), r.detail});
      continue;
    }
    by_task[r.task].push_back(&r);
  }
  for (auto &[name, list] : by_task) {
    Task t;
    t.name = name;
    for (const Run *r : list) t.goal = t.goal || r->goal;
    std::map<Variant, Group> groups;
    for (const Run *r : list) {
      if (t.goal && !r->goal) {
        excluded.push_back(
            {r->dir, "unusable",
             "eval.csv has no success_rate, other runs of " + name + " have"});
        continue;
      }
      const std::vector<double> all = r->eval.values(metric_column(t.goal));
      std::vector<double> v;
      for (double x : all)
        if (std::isfinite(x)) v.push_back(x);
      if (v.empty()) {
        excluded.push_back({r->dir, "unusable",
                            std::string("eval.csv has no ") +
                                metric_column(t.goal) + " values"});
        continue;
      }
      const std::size_t n = std::min<std::size_t>(opt.last, v.size());
      const std::vector<double> tail(v.end() - std::ptrdiff_t(n), v.end());
      Group &g = groups[Variant{r->algorithm, r->critic, r->actor}];
      g.task = name;
      g.variant = Variant{r->algorithm, r->critic, r->actor};
      g.runs.push_back({r, mean_of(tail), n});
      if (n < opt.last)
        warnings.push_back(r->dir + ": only " + std::to_string(n) +
                           " evaluation" + (n == 1 ? "" : "s") + " (--last " +
                           std::to_string(opt.last) +
                           "); its final performance averages those");
      if (!r->train_problem.empty())
        warnings.push_back(r->train_problem +
                           " (train.csv: no vMF diagnostics from this run; "
                           "its evaluations are used)");
    }
    for (auto &[v, g] : groups) {
      std::sort(g.runs.begin(), g.runs.end(),
                [](const Scored &a, const Scored &b) {
                  return std::tie(a.run->seed, a.run->dir) <
                         std::tie(b.run->seed, b.run->dir);
                });
      t.groups.push_back(std::move(g));
    }
    if (!t.groups.empty()) tasks.push_back(std::move(t));
  }

  // Colours: one per variant, the same in every figure.
  std::set<Variant> all;
  for (const Task &t : tasks)
    for (const Group &g : t.groups) all.insert(g.variant);
  std::size_t i = 0;
  for (const Variant &v : all) colors[v] = palette()[i++ % palette().size()];
}

void Report::score() {
  static const std::set<std::string> kIgnored = {
      "run.seed",    "run.out",        "run.progress",
      "run.threads", "env.action_log", "plugin_paths"};
  for (Task &t : tasks) {
    double scale = 0;
    for (Group &g : t.groups) {
      std::vector<double> s;
      std::map<int64_t, int> seeds;
      for (const Scored &r : g.runs) {
        s.push_back(r.score);
        ++seeds[r.run->seed];
      }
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
      scale = std::max(scale, std::fabs(g.mean));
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
      if (!differ.empty()) {
        std::string list;
        for (std::size_t i = 0; i < differ.size() && i < 8; ++i)
          list += (i ? ", " : "") + differ[i];
        if (differ.size() > 8) list += ", ...";
        warnings.push_back(who + ": the pooled runs differ in " + list +
                           " (they are averaged as seeds of one variant)");
      }
    }
    for (Group &g : t.groups) {
      if (g.variant.baseline()) {
        g.baseline_mean = g.mean;
        g.improvement = 100;
        g.note = "baseline";
        g.cost = std::isfinite(g.cpu) ? 1.0 : NAN;
        continue;
      }
      const Group *base = nullptr;
      for (const Group &b : t.groups)
        if (b.variant == Variant{g.variant.algorithm, g.variant.critic, "same"})
          base = &b;
      if (!base) {
        g.note = "no baseline";
        continue;
      }
      g.baseline_mean = base->mean;
      if (base->cpu > 0) g.cost = g.cpu / base->cpu;
      if (!(std::fabs(base->mean) > 0.01 * scale)) {
        g.note = "baseline near 0";
        continue;
      }
      g.improvement =
          100.0 * (1.0 + (g.mean - base->mean) / std::fabs(base->mean));
      if (g.runs.size() < 2 || base->runs.size() < 2) continue;
      std::vector<double> mine, theirs;
      for (const Scored &r : g.runs) mine.push_back(r.score);
      for (const Scored &r : base->runs) theirs.push_back(r.score);
      HostRng rng(text_seed(t.name + "\n" + g.variant.label()));
      g.boot.resize(kResamples);
      int better = 0;
      for (double &x : g.boot) {
        const double m = resampled_mean(mine, rng);
        const double b = resampled_mean(theirs, rng);
        x = 100.0 * (1.0 + (m - b) / std::fabs(b));
        better += m > b;
      }
      g.lo = quantile(g.boot, 0.025);
      g.hi = quantile(g.boot, 0.975);
      g.share_better = double(better) / kResamples;  // = share above 100%
    }
  }
}

void Report::save(const std::string &name, const std::string &svg_text) {
  const fs::path file = fs::path(opt.out) / name;
  std::ofstream f(file, std::ios::binary);
  f << svg_text;
  if (!f)
    throw RunError(file.string() + ": cannot write: " + std::strerror(errno));
  figures.push_back(name);
}

void Report::curves_figure(Task &t) {
  svg::Panel panel;
  panel.title = std::string("evaluation ") + metric_name(t.goal);
  panel.x_label = "environment steps";
  panel.y_label = t.goal ? "success rate (fraction of evaluation episodes)"
                         : "return (sum of rewards per episode)";
  if (t.goal) panel.fixed_y = true, panel.y_min = 0, panel.y_max = 1;
  std::vector<svg::LegendEntry> legend;
  for (const Group &g : t.groups) {
    std::vector<std::pair<std::vector<double>, std::vector<double>>> in;
    for (const Scored &r : g.runs)
      in.emplace_back(r.run->eval.values("step"),
                      r.run->eval.values(metric_column(t.goal)));
    const Curve c = aggregate(in, true);
    if (c.dropped)
      warnings.push_back(t.name + " " + g.variant.label() +
                         ": the runs were evaluated at different steps; the "
                         "curve shows the steps all of them have");
    svg::Series s;
    s.label = g.variant.label() + " (" + std::to_string(g.runs.size()) +
              (g.runs.size() == 1 ? " seed)" : " seeds)");
    s.color = colors[g.variant];
    s.dashed = g.variant.baseline();
    s.x = c.x;
    s.y = c.mean;
    s.lo = c.lo;
    s.hi = c.hi;
    legend.push_back({s.label, s.color, s.dashed});
    panel.series.push_back(std::move(s));
  }
  t.curves_file = unique_name("curves-" + file_part(t.name));
  save(t.curves_file,
       svg::line_chart(t.name + ": learning curves",
                       "mean over seeds; band: \u00b11 sample standard "
                       "deviation over seeds (variants with 2 or more seeds); "
                       "dashed: baseline (actor_sampler = same)",
                       {panel}, legend));
}

void Report::vmf_figure(Task &t) {
  static const struct {
    const char *metric, *title, *y;
    bool unit;
  } kMetrics[] = {
      {"kappa_mean", "concentration \u03ba (batch mean)", "kappa_mean", false},
      {"r_mean", "mean resultant length R (batch mean)", "r_mean", true},
      {"ess_frac", "effective sample size / N", "ess_frac", true},
  };
  std::vector<svg::Panel> panels;
  for (const auto &m : kMetrics) {
    svg::Panel p;
    p.title = m.title;
    p.x_label = "environment steps";
    p.y_label = m.y;
    if (m.unit) p.fixed_y = true, p.y_min = 0, p.y_max = 1;
    panels.push_back(p);
  }
  std::vector<svg::LegendEntry> legend;
  for (const Group &g : t.groups)
    for (const char *part : {"actor_sampler", "critic_sampler"}) {
      // The seeds that logged the diagnostics (a run with a broken
      // train.csv has a warning already and is left out of this figure).
      const std::string key = std::string(part) + "/kappa_mean";
      std::vector<const Run *> with;
      for (const Scored &r : g.runs)
        if (r.run->train.column(key) >= 0) with.push_back(r.run);
      if (with.empty()) continue;
      for (const Scored &r : g.runs)
        if (r.run->train.column(key) < 0 && r.run->train_problem.empty())
          warnings.push_back(r.run->dir + "/train.csv: no column " + key +
                             " (other seeds of " + t.name + " " +
                             g.variant.label() +
                             " have it); left out of the vMF diagnostics");
      const std::size_t n = with.size();
      std::string seeds = std::to_string(n);
      if (n < g.runs.size()) seeds += " of " + std::to_string(g.runs.size());
      svg::LegendEntry e{
          g.variant.label() + ": " + part + " (" + seeds +
              (n == 1 && n == g.runs.size() ? " seed)" : " seeds)"),
          colors[g.variant], std::string(part) == "critic_sampler"};
      for (std::size_t i = 0; i < panels.size(); ++i) {
        std::vector<std::pair<std::vector<double>, std::vector<double>>> in;
        for (const Run *r : with)
          in.emplace_back(
              r->train.values("step"),
              r->train.values(std::string(part) + "/" + kMetrics[i].metric));
        const Curve c = aggregate(in, true);
        svg::Series s{e.label, e.color, e.dashed, c.x, c.mean, c.lo, c.hi};
        panels[i].series.push_back(std::move(s));
      }
      legend.push_back(e);
    }
  if (legend.empty()) return;
  t.vmf_file = unique_name("vmf-" + file_part(t.name));
  save(t.vmf_file,
       svg::line_chart(t.name + ": vMF diagnostics over training (train.csv)",
                       "mean over seeds at the log steps every seed has; "
                       "band: \u00b11 sample standard deviation; dashed: the "
                       "vMF sampler is the critic sampler",
                       panels, legend));
}

void Report::actions_figure(Task &t) {
  // Several runs naming one file: it holds only the last writer's actions.
  struct Found {
    const Group *group;
    const Scored *run;
    std::string file;
  };
  std::vector<Found> found;
  std::map<std::string, std::vector<std::string>> by_file;
  for (const Group &g : t.groups)
    for (const Scored &r : g.runs) {
      std::string configured;
      const std::string file = report::find_action_log(*r.run, configured);
      if (!configured.empty())
        warnings.push_back(r.run->dir + ": action log '" + configured +
                           "' ([env] action_log) not found in the run folder "
                           "or the current folder");
      if (file.empty()) continue;
      std::error_code ec;
      fs::path key = fs::weakly_canonical(file, ec);
      if (ec) key = file;
      by_file[key.string()].push_back(r.run->dir);
      found.push_back({&g, &r, key.string()});
    }
  std::vector<svg::ActionPath> paths;
  std::set<std::pair<double, double>> targets;
  std::map<Variant, int> drawn;
  double bound = 0;
  for (const Found &f : found) {
    const Run &run = *f.run->run;
    if (by_file[f.file].size() > 1) {
      warnings.push_back(f.file + " is the action log of " +
                         std::to_string(by_file[f.file].size()) +
                         " runs (it holds the actions of whichever wrote it "
                         "last); not drawn for " +
                         run.dir);
      continue;
    }
    report::ActionLog log;
    try {
      log = report::read_action_log(f.file);
    } catch (const report::CsvError &e) {
      warnings.push_back(std::string(e.what()) + " (action log of " + run.dir +
                         ", not drawn)");
      continue;
    }
    // Instance numbers in creation order: the trainer creates the training
    // environment first, then the evaluation environment.
    std::set<double> instances;
    for (const auto &row : log.rows) instances.insert(row.instance);
    if (instances.empty()) continue;
    const double train_id = *instances.begin();
    const double eval_id =
        instances.size() > 1 ? *std::next(instances.begin()) : NAN;
    if (instances.size() > 2)
      warnings.push_back(f.file + ": rows of " +
                         std::to_string(instances.size()) +
                         " environment instances; drawn: the first two "
                         "(training, evaluation)");
    const double warmup = run.setting_real("run.warmup_steps", 0);
    std::vector<std::pair<double, double>> train, eval;
    for (const auto &row : log.rows) {
      if (row.instance == train_id && row.step > warmup)
        train.emplace_back(row.a0, row.a1);
      else if (row.instance == eval_id)
        eval.emplace_back(row.a0, row.a1);
    }
    svg::ActionPath p;
    p.color = colors[f.group->variant];
    // At most 400 training actions per run, evenly spaced.
    const std::size_t keep = 400;
    for (std::size_t i = 0; i < train.size(); ++i)
      if (train.size() <= keep ||
          i * keep / train.size() != (i + 1) * keep / train.size())
        p.dots.push_back(train[i]);
    // One point per evaluation: the mean action of its episodes (one per
    // evaluation context; the reward ignores the context, so a policy that
    // has learnt the task aims at a* in all of them).
    const double per = std::max(1.0, run.setting_real("run.eval_episodes", 1));
    const std::size_t n = std::size_t(per);
    for (std::size_t i = 0; i + n <= eval.size(); i += n) {
      double a = 0, b = 0;
      for (std::size_t k = i; k < i + n; ++k)
        a += eval[k].first / double(n), b += eval[k].second / double(n);
      p.path.emplace_back(a, b);
    }
    paths.push_back(std::move(p));
    ++drawn[f.group->variant];
    targets.insert({run.setting_real("env.target_x", 0.5),
                    run.setting_real("env.target_y", -0.3)});
    bound = std::max(bound, run.setting_real("env.action_bound", 1.0));
  }
  if (paths.empty()) {
    warnings.push_back(t.name +
                       ": no action log to draw (set [env] "
                       "action_log, or put actions.csv in the run "
                       "folder)");
    return;
  }
  std::vector<svg::LegendEntry> legend;
  for (const auto &[v, n] : drawn)
    legend.push_back(
        {v.label() + " (" + std::to_string(n) + (n == 1 ? " run)" : " runs)"),
         colors[v], false});
  t.actions_file = unique_name("actions-" + file_part(t.name));
  save(t.actions_file,
       svg::action_chart(
           t.name + ": the policy's action in action space",
           "lines: the deterministic action at each evaluation, one per run; "
           "dots: training actions after warm-up; circled cross: the optimum",
           bound, {targets.begin(), targets.end()}, paths, legend));
}

void Report::write_figures() {
  for (Task &t : tasks) {
    curves_figure(t);
    vmf_figure(t);
    if (t.name == "shooting") actions_figure(t);
  }
}

std::string improvement_text(const Group &g) {
  if (g.note == "baseline") return "100.0% (baseline)";
  if (std::isfinite(g.improvement)) return fixed(g.improvement, 1) + "%";
  return "n/a (" + g.note + ")";
}

/// "[lo%, hi%]", "-" for a baseline, or why there is no interval.
std::string interval_text(double lo, double hi, bool baseline) {
  if (baseline) return "-";
  if (!std::isfinite(lo)) return "n/a";
  return "[" + fixed(lo, 1) + "%, " + fixed(hi, 1) + "%]";
}

/// Seconds as "42 s", "7.1 min" or "2.3 h"; "n/a" when unknown.
std::string seconds_text(double s) {
  if (!std::isfinite(s)) return "n/a";
  if (s < 100) return fixed(s, 0) + " s";
  if (s < 6000) return fixed(s / 60, 1) + " min";
  return fixed(s / 3600, 1) + " h";
}

std::string cost_text(double cost) {
  return std::isfinite(cost) ? fixed(cost, 2) + "x" : "n/a";
}

std::string share_text(double share) {
  return std::isfinite(share) ? fixed(100.0 * share, 0) + "%" : "n/a";
}

/// Per variant: the mean improvement over the tasks that have one.
struct Average {
  Variant variant;
  double mean = NAN;
  std::vector<std::string> tasks;
  /// Bootstrap interval of the mean, when every task in it has one.
  double lo = NAN, hi = NAN, share_better = NAN;
};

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
      std::vector<double> boot(kResamples, 0.0);
      for (const auto &[name, g] : list)
        for (int b = 0; b < kResamples; ++b)
          boot[b] += g->boot[b] / double(list.size());
      a.lo = quantile(boot, 0.025);
      a.hi = quantile(boot, 0.975);
      a.share_better =
          double(std::count_if(boot.begin(), boot.end(),
                               [](double x) { return x > 100.0; })) /
          kResamples;
    }
    out.push_back(a);
  }
  return out;
}

std::string Report::results_text(bool md) const {
  std::ostringstream out;
  auto heading = [&](const std::string &h) {
    out << (md ? "\n## " + md_cell(h) + "\n\n" : "\n" + h + "\n");
  };
  auto table = [&](const Table &t) { out << (md ? markdown(t) : plain(t)); };
  for (const Task &t : tasks) {
    heading(t.name + ": final " + metric_name(t.goal));
    Table tab;
    tab.head = {
        "algorithm",
        "critic sampler",
        "actor sampler",
        "seeds",
        std::string("final ") + metric_name(t.goal) + " (mean \u00b1 sd)",
        "vs baseline",
        "95% interval",
        "better in",
        "CPU per run",
        "CPU vs baseline"};
    tab.right = {false, false, false, true, true, true, true, true, true, true};
    for (const Group &g : t.groups) {
      const int d = t.goal ? 3 : decimals_for(g.mean);
      tab.rows.push_back(
          {g.variant.algorithm, g.variant.critic, g.variant.actor,
           std::to_string(g.runs.size()),
           fixed(g.mean, d) + " \u00b1 " +
               (std::isfinite(g.sd) ? fixed(g.sd, d) : "n/a"),
           improvement_text(g), interval_text(g.lo, g.hi, g.variant.baseline()),
           g.variant.baseline() ? "-" : share_text(g.share_better),
           seconds_text(g.cpu), cost_text(g.cost)});
    }
    table(tab);
    if (md) {
      out << "\n";
      if (!t.curves_file.empty())
        out << "![" << md_cell(t.name) << ": learning curves](" << t.curves_file
            << ")\n\n";
      if (!t.vmf_file.empty())
        out << "![" << md_cell(t.name) << ": vMF diagnostics](" << t.vmf_file
            << ")\n\n";
      if (!t.actions_file.empty())
        out << "![" << md_cell(t.name) << ": actions](" << t.actions_file
            << ")\n\n";
    }
  }
  if (!tasks.empty()) {
    heading("Average improvement over tasks");
    Table tab;
    tab.head = {"algorithm",        "critic sampler", "actor sampler", "tasks",
                "mean improvement", "95% interval",   "better in",     "over"};
    tab.right = {false, false, false, true, true, true, true, false};
    for (const Average &a : averages(tasks))
      tab.rows.push_back(
          {a.variant.algorithm, a.variant.critic, a.variant.actor,
           std::to_string(a.tasks.size()),
           a.tasks.empty() ? "n/a" : fixed(a.mean, 1) + "%",
           interval_text(a.lo, a.hi, a.variant.baseline()),
           a.variant.baseline() ? "-" : share_text(a.share_better),
           a.tasks.empty() ? "-" : [&] {
             std::string s;
             for (std::size_t i = 0; i < a.tasks.size(); ++i)
               s += (i ? ", " : "") + a.tasks[i];
             return s;
           }()});
    table(tab);
  }
  heading("Runs not included (" + std::to_string(excluded.size()) + ")");
  if (excluded.empty()) {
    out << (md ? "None: every run folder found is finished and readable.\n"
               : "  none\n");
  } else {
    Table tab;
    tab.head = {"run", "state", "detail"};
    for (const Excluded &e : excluded)
      tab.rows.push_back({e.dir, e.state, e.detail.empty() ? "-" : e.detail});
    table(tab);
  }
  if (!warnings.empty()) {
    heading("Warnings (" + std::to_string(warnings.size()) + ")");
    for (const std::string &w : warnings)
      out << (md ? "- " + md_cell(w) : "  " + w) << "\n";
  }
  return out.str();
}

void Report::write_csv(const fs::path &file) const {
  std::ofstream f(file, std::ios::binary);
  f << "task,metric,algorithm,critic_sampler,actor_sampler,seeds,seed_list,"
       "final_mean,final_std,baseline_mean,improvement_pct,note,tasks,"
       "improvement_lo_pct,improvement_hi_pct,share_better,wall_s,cpu_s,"
       "cpu_vs_baseline\n";
  auto row = [&](const std::vector<std::string> &cells) {
    for (std::size_t i = 0; i < cells.size(); ++i)
      f << (i ? "," : "") << csv_field(cells[i]);
    f << "\n";
  };
  for (const Task &t : tasks)
    for (const Group &g : t.groups) {
      std::string seeds;
      for (std::size_t i = 0; i < g.runs.size(); ++i)
        seeds += (i ? " " : "") + std::to_string(g.runs[i].run->seed);
      row({t.name, t.goal ? "success_rate" : "return", g.variant.algorithm,
           g.variant.critic, g.variant.actor, std::to_string(g.runs.size()),
           seeds, exact(g.mean), exact(g.sd), exact(g.baseline_mean),
           exact(g.improvement), g.note == "baseline" ? "baseline" : g.note, "",
           exact(g.lo), exact(g.hi), exact(g.share_better), exact(g.wall),
           exact(g.cpu), exact(g.cost)});
    }
  for (const Average &a : averages(tasks)) {
    std::string list;
    for (std::size_t i = 0; i < a.tasks.size(); ++i)
      list += (i ? " " : "") + a.tasks[i];
    row({"(average)", "", a.variant.algorithm, a.variant.critic,
         a.variant.actor, "", "", "", "", "", exact(a.mean),
         a.tasks.empty() ? "no task with an improvement" : list,
         std::to_string(a.tasks.size()), exact(a.lo), exact(a.hi),
         exact(a.share_better), "", "", ""});
  }
  if (!f)
    throw RunError(file.string() + ": cannot write: " + std::strerror(errno));
}

std::string Report::command() const {
  std::string c = "vmfer report";
  for (const auto &i : opt.inputs) c += " " + shell_word(i);
  c += " --last " + std::to_string(opt.last) + " --out " + shell_word(opt.out);
  return c;
}

void Report::write_markdown(const fs::path &file) const {
  std::size_t pooled = 0;
  for (const Task &t : tasks)
    for (const Group &g : t.groups) pooled += g.runs.size();
  std::ofstream f(file, std::ios::binary);
  f << "# vmfer report\n\n"
    << "Made by `" << command() << "`: " << runs.size() << " run folder"
    << (runs.size() == 1 ? "" : "s") << " found, " << pooled << " pooled, "
    << excluded.size() << " not included (listed below).\n\n"
    << "Final performance of a run: the mean of its last " << opt.last
    << " evaluation" << (opt.last == 1 ? "" : "s")
    << " (eval.csv `return_mean`, or `success_rate` for goal tasks). A row "
       "pools the seeds of one task and variant (algorithm / critic sampler "
       "/ actor sampler): mean \u00b1 sample standard deviation over seeds. "
       "**vs baseline** compares the mean with the same task, algorithm and "
       "critic sampler with `actor_sampler = \"same\"` (100%): "
       "100% \u00d7 (1 + (variant \u2212 baseline) / |baseline|), i.e. "
       "variant / baseline for a positive baseline and above 100% whenever "
       "the variant is better; n/a when |baseline| is at most 1% of the "
       "largest |mean| of the task. The average improvement is the mean of "
       "a variant's improvements over the tasks that have one. **95% "
       "interval**: percentile bootstrap over seeds (10000 resamples of the "
       "variant's and the baseline's seeds, each with replacement), shown "
       "when both have 2 or more seeds; **better in**: the share of those "
       "resamples in which the variant is above the baseline. With few seeds "
       "the bootstrap understates the spread; read it as a guide, not a "
       "test. **CPU per run**: the mean CPU time of a run (train.csv "
       "`cpu_time_s` at its end), and its ratio to the baseline's.\n"
    << results_text(true);
  f << "\n## Runs pooled\n\n";
  Table tab;
  tab.head = {"run",  "task",        "variant",
              "seed", "evaluations", "final performance"};
  tab.right = {false, false, false, true, true, true};
  for (const Task &t : tasks)
    for (const Group &g : t.groups)
      for (const Scored &r : g.runs)
        tab.rows.push_back({r.run->dir, t.name, g.variant.label(),
                            std::to_string(r.run->seed), std::to_string(r.used),
                            exact(r.score)});
  f << markdown(tab);
  if (!f)
    throw RunError(file.string() + ": cannot write: " + std::strerror(errno));
}

}  // namespace

int report_command(const ReportOptions &options) {
  ReportOptions opt = options;
  if (opt.out.empty()) opt.out = "report";
  if (opt.last < 1) throw ConfigError("--last must be at least 1");
  if (opt.inputs.empty()) throw ConfigError("give at least one run folder");

  Report r(opt);
  r.collect();
  r.score();

  std::error_code ec;
  fs::create_directories(opt.out, ec);
  if (ec || !fs::is_directory(opt.out, ec))
    throw RunError(opt.out + ": cannot create the report folder" +
                   (ec ? ": " + ec.message() : std::string()));
  r.write_figures();
  r.write_csv(fs::path(opt.out) / "report.csv");
  r.write_markdown(fs::path(opt.out) / "report.md");

  std::size_t pooled = 0;
  for (const Task &t : r.tasks)
    for (const Group &g : t.groups) pooled += g.runs.size();
  std::printf(
      "vmfer report: %zu run folder%s, %zu pooled, %zu not included; "
      "final performance = mean of the last %u evaluation%s\n",
      r.runs.size(), r.runs.size() == 1 ? "" : "s", pooled, r.excluded.size(),
      opt.last, opt.last == 1 ? "" : "s");
  if (r.tasks.empty())
    std::printf("\nno finished run with evaluations: nothing to tabulate\n");
  std::fputs(r.results_text(false).c_str(), stdout);
  std::printf("\nwrote %s/report.md, %s/report.csv", opt.out.c_str(),
              opt.out.c_str());
  for (const std::string &f : r.figures) std::printf(", %s", f.c_str());
  std::printf("\n");
  return 0;
}

}  // namespace vmfer::host
