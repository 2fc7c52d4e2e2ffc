// The figures of `vmfer report`, one SVG file each: per task the learning
// curves, the vMF diagnostics of train.csv (when some run logged them) and,
// for the shooting task, the policy's actions in action space. A variant
// has one colour in every figure.
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>

#include "core/errors.hpp"
#include "report/format.hpp"
#include "report/groups.hpp"
#include "report/statistics.hpp"
#include "report/svg.hpp"

namespace vmfer::host::report {

namespace fs = std::filesystem;

namespace {

const std::vector<std::string> &palette() {
  // Okabe-Ito, without yellow (too light on white), then a few more.
  static const std::vector<std::string> p = {
      "#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00",
      "#56B4E9", "#000000", "#8C564B", "#7F7F7F", "#BCBD22"};
  return p;
}

/// One colour per variant, the same in every figure.
void assign_colors(Report &rep) {
  std::set<Variant> all;
  for (const Task &t : rep.tasks)
    for (const Group &g : t.groups) all.insert(g.variant);
  std::size_t i = 0;
  for (const Variant &v : all)
    rep.colors[v] = palette()[i++ % palette().size()];
}

/// stem.svg, or stem-2.svg, ... when a figure has that name already.
std::string unique_name(Report &rep, const std::string &stem) {
  std::string name = stem + ".svg";
  for (int i = 2; !rep.used_names.insert(name).second; ++i)
    name = stem + "-" + std::to_string(i) + ".svg";
  return name;
}

void save(Report &rep, const std::string &name, const std::string &svg_text) {
  const fs::path file = fs::path(rep.opt.out) / name;
  std::ofstream f(file, std::ios::binary);
  f << svg_text;
  if (!f)
    throw RunError(file.string() + ": cannot write: " + std::strerror(errno));
  rep.figures.push_back(name);
}

/// The runs of a group, for messages: their folders, comma-separated.
std::string run_list(const Group &g) {
  std::string out;
  for (const Scored &r : g.runs) out += (out.empty() ? "" : ", ") + r.run->dir;
  return out;
}

void curves_figure(Report &rep, Task &t) {
  svg::Panel panel;
  panel.title = std::string("evaluation ") + metric_name(t.goal);
  panel.x_label = "environment steps";
  panel.y_label = t.goal ? "success rate (fraction of evaluation episodes)"
                         : "return (sum of rewards per episode)";
  if (t.goal) panel.fixed_y = true, panel.y_min = 0, panel.y_max = 1;
  std::vector<svg::LegendEntry> legend;
  std::string apart;  // variants whose seeds share no evaluation step
  for (const Group &g : t.groups) {
    std::vector<const CsvSummary *> files;
    for (const Scored &r : g.runs) files.push_back(&r.run->eval);
    std::vector<std::string> problems;
    const Curve c =
        merged_curves(files, {metric_column(t.goal)}, true, problems).front();
    for (const std::string &p : problems)
      rep.warnings.push_back(p + " (read again for the learning curves)");
    svg::Series s;
    s.label = g.variant.label() + " (" + std::to_string(g.runs.size()) +
              (g.runs.size() == 1 ? " seed)" : " seeds)");
    if (c.x.empty() && c.dropped) {
      rep.warnings.push_back(
          t.name + " " + g.variant.label() +
          ": the runs have no evaluation step in common (" + run_list(g) +
          "); the figure has no curve of them, the table pools their final "
          "performance");
      s.label += ": no evaluation step in common, no curve";
      apart += (apart.empty() ? "" : ", ") + g.variant.label();
    } else if (c.dropped) {
      rep.warnings.push_back(t.name + " " + g.variant.label() +
                             ": the runs were evaluated at different steps; "
                             "the curve shows the steps all of them have");
    }
    s.color = rep.colors[g.variant];
    s.dashed = g.variant.baseline();
    s.x = c.x;
    s.y = c.mean;
    s.lo = c.lo;
    s.hi = c.hi;
    legend.push_back({s.label, s.color, s.dashed});
    panel.series.push_back(std::move(s));
  }
  std::string note =
      "mean over seeds; band: \u00b11 sample standard deviation over seeds "
      "(variants with 2 or more seeds); dashed: baseline (actor_sampler = "
      "same)";
  if (!apart.empty()) {
    note += ". No curve of " + apart +
            ": its seeds have no evaluation step in common (the table pools "
            "them)";
    panel.empty = "no evaluation step common to all seeds";
  }
  t.curves_file = unique_name(rep, "curves-" + file_part(t.name));
  save(rep, t.curves_file,
       svg::line_chart(t.name + ": learning curves", note, {panel}, legend));
}

/// The vMF diagnostics of train.csv: one panel per metric.
struct VmfMetric {
  const char *metric, *title, *y;
  bool unit;
};
const VmfMetric kVmfMetrics[] = {
    {"kappa_mean", "concentration \u03ba (batch mean)", "kappa_mean", false},
    {"r_mean", "mean resultant length R (batch mean)", "r_mean", true},
    {"ess_frac", "effective sample size / N", "ess_frac", true},
};

/// The series of one sampler part (actor_sampler or critic_sampler) of a
/// group in every panel, and its legend entry; nothing when no seed of
/// the group logged that part's diagnostics.
void vmf_series(Report &rep, const Task &t, const Group &g, const char *part,
                std::vector<svg::Panel> &panels,
                std::vector<svg::LegendEntry> &legend) {
  // The seeds that logged the diagnostics (a run with a broken train.csv
  // has a warning already and is left out of this figure).
  const std::string key = std::string(part) + "/kappa_mean";
  std::vector<const Run *> with;
  for (const Scored &r : g.runs)
    if (r.run->train.column(key) >= 0) with.push_back(r.run);
  if (with.empty()) return;
  for (const Scored &r : g.runs)
    if (r.run->train.column(key) < 0 && r.run->train_problem.empty())
      rep.warnings.push_back(r.run->dir + "/train.csv: no column " + key +
                             " (other seeds of " + t.name + " " +
                             g.variant.label() +
                             " have it); left out of the vMF diagnostics");
  const std::size_t n = with.size();
  std::string seeds = std::to_string(n);
  if (n < g.runs.size()) seeds += " of " + std::to_string(g.runs.size());
  svg::LegendEntry e{g.variant.label() + ": " + part + " (" + seeds +
                         (n == 1 && n == g.runs.size() ? " seed)" : " seeds)"),
                     rep.colors[g.variant],
                     std::string(part) == "critic_sampler"};
  std::vector<const CsvSummary *> files;
  for (const Run *r : with) files.push_back(&r->train);
  std::vector<std::string> ys;
  for (const VmfMetric &m : kVmfMetrics)
    ys.push_back(std::string(part) + "/" + m.metric);
  std::vector<std::string> problems;
  const std::vector<Curve> curves = merged_curves(files, ys, true, problems);
  for (const std::string &p : problems)
    rep.warnings.push_back(p + " (read again for the vMF diagnostics)");
  for (std::size_t i = 0; i < panels.size(); ++i) {
    const Curve &c = curves[i];
    svg::Series s{e.label, e.color, e.dashed, c.x, c.mean, c.lo, c.hi};
    panels[i].series.push_back(std::move(s));
  }
  legend.push_back(e);
}

void vmf_figure(Report &rep, Task &t) {
  std::vector<svg::Panel> panels;
  for (const auto &m : kVmfMetrics) {
    svg::Panel p;
    p.title = m.title;
    p.x_label = "environment steps";
    p.y_label = m.y;
    if (m.unit) p.fixed_y = true, p.y_min = 0, p.y_max = 1;
    panels.push_back(p);
  }
  std::vector<svg::LegendEntry> legend;
  for (const Group &g : t.groups)
    for (const char *part : {"actor_sampler", "critic_sampler"})
      vmf_series(rep, t, g, part, panels, legend);
  if (legend.empty()) return;
  t.vmf_file = unique_name(rep, "vmf-" + file_part(t.name));
  save(rep, t.vmf_file,
       svg::line_chart(t.name + ": vMF diagnostics over training (train.csv)",
                       "mean over seeds at the log steps every seed has; "
                       "band: \u00b11 sample standard deviation; dashed: the "
                       "vMF sampler is the critic sampler",
                       panels, legend));
}

/// A run's action log, found.
struct Found {
  const Group *group;
  const Scored *run;
  std::string file;
};

/// The action logs of a task's runs; by_file lists the runs naming each
/// file (several runs naming one file: it holds only the last writer's
/// actions).
std::vector<Found> find_action_logs(
    Report &rep, const Task &t,
    std::map<std::string, std::vector<std::string>> &by_file) {
  std::vector<Found> found;
  for (const Group &g : t.groups)
    for (const Scored &r : g.runs) {
      std::string configured;
      const std::string file = find_action_log(*r.run, configured);
      if (!configured.empty())
        rep.warnings.push_back(r.run->dir + ": action log '" + configured +
                               "' ([env] action_log) not found in the run "
                               "folder or the current folder");
      if (file.empty()) continue;
      std::error_code ec;
      fs::path key = fs::weakly_canonical(file, ec);
      if (ec) key = file;
      by_file[key.string()].push_back(r.run->dir);
      found.push_back({&g, &r, key.string()});
    }
  return found;
}

/// The path of one run from its action log: the training actions after
/// warm-up as dots (at most 400, evenly spaced) and the mean action of
/// each evaluation as the path. False when the log holds no row.
bool action_path(Report &rep, const Run &run, const std::string &file,
                 const ActionLog &log, svg::ActionPath &p) {
  // Instance numbers in creation order: the trainer creates the training
  // environment first, then the evaluation environment.
  std::set<double> instances;
  for (const auto &row : log.rows) instances.insert(row.instance);
  if (instances.empty()) return false;
  const double train_id = *instances.begin();
  const double eval_id =
      instances.size() > 1 ? *std::next(instances.begin()) : NAN;
  if (instances.size() > 2)
    rep.warnings.push_back(file + ": rows of " +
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
  return true;
}

void actions_figure(Report &rep, Task &t) {
  std::map<std::string, std::vector<std::string>> by_file;
  const std::vector<Found> found = find_action_logs(rep, t, by_file);
  std::vector<svg::ActionPath> paths;
  std::set<std::pair<double, double>> targets;
  std::map<Variant, int> drawn;
  double bound = 0;
  for (const Found &f : found) {
    const Run &run = *f.run->run;
    if (by_file[f.file].size() > 1) {
      rep.warnings.push_back(f.file + " is the action log of " +
                             std::to_string(by_file[f.file].size()) +
                             " runs (it holds the actions of whichever wrote "
                             "it last); not drawn for " +
                             run.dir);
      continue;
    }
    ActionLog log;
    try {
      log = read_action_log(f.file);
    } catch (const CsvError &e) {
      rep.warnings.push_back(std::string(e.what()) + " (action log of " +
                             run.dir + ", not drawn)");
      continue;
    }
    svg::ActionPath p;
    p.color = rep.colors[f.group->variant];
    if (!action_path(rep, run, f.file, log, p)) continue;
    paths.push_back(std::move(p));
    ++drawn[f.group->variant];
    targets.insert({run.setting_real("env.target_x", 0.5),
                    run.setting_real("env.target_y", -0.3)});
    bound = std::max(bound, run.setting_real("env.action_bound", 1.0));
  }
  if (paths.empty()) {
    rep.warnings.push_back(t.name +
                           ": no action log to draw (set [env] "
                           "action_log, or put actions.csv in the run "
                           "folder)");
    return;
  }
  std::vector<svg::LegendEntry> legend;
  for (const auto &[v, n] : drawn)
    legend.push_back(
        {v.label() + " (" + std::to_string(n) + (n == 1 ? " run)" : " runs)"),
         rep.colors[v], false});
  t.actions_file = unique_name(rep, "actions-" + file_part(t.name));
  save(rep, t.actions_file,
       svg::action_chart(
           t.name + ": the policy's action in action space",
           "lines: the deterministic action at each evaluation, one per run; "
           "dots: training actions after warm-up; circled cross: the optimum",
           bound, {targets.begin(), targets.end()}, paths, legend));
}

/// One performance profile per algorithm and critic sampler that has a
/// variant besides its baseline: for every variant, the fraction of its
/// runs (the tasks it has a usable baseline in, pooled) whose normalised
/// score is above tau, over tau from the lowest to the highest score, with
/// a 95% stratified bootstrap band.
void profile_figures(Report &rep) {
  std::map<std::pair<std::string, std::string>, std::vector<const Aggregate *>>
      families;
  for (const Aggregate &a : rep.aggregates)
    families[{a.variant.algorithm, a.variant.critic}].push_back(&a);
  for (const auto &[family, members] : families) {
    if (members.size() < 2) continue;
    double lo = INFINITY, hi = -INFINITY;
    for (const Aggregate *a : members)
      for (const auto &runs : a->normalised)
        for (double x : runs) lo = std::min(lo, x), hi = std::max(hi, x);
    if (!(hi > lo)) continue;
    constexpr int kPoints = 101;
    std::vector<double> taus;
    for (int k = 0; k < kPoints; ++k)
      taus.push_back(lo + (hi - lo) * k / (kPoints - 1));
    svg::Panel panel;
    panel.title = "runs above each normalised score";
    panel.x_label = "normalised score \u03c4 (1 = the baseline's mean)";
    panel.y_label = "fraction of runs with score > \u03c4";
    panel.fixed_y = true, panel.y_min = 0, panel.y_max = 1;
    std::vector<svg::LegendEntry> legend;
    for (const Aggregate *a : members) {
      svg::Series s;
      s.label = a->variant.label() + " (" + std::to_string(a->runs) + " runs)";
      s.color = rep.colors[a->variant];
      s.dashed = a->variant.baseline();
      s.x = taus;
      const auto band = robust::profile_intervals(
          a->normalised, taus, int(rep.opt.resamples),
          text_seed("(profile)\n" + a->variant.label()));
      for (const robust::Interval &i : band) {
        s.y.push_back(i.point);
        s.lo.push_back(i.lo);
        s.hi.push_back(i.hi);
      }
      legend.push_back({s.label, s.color, s.dashed});
      panel.series.push_back(std::move(s));
    }
    const std::string name =
        unique_name(rep, "profile-" + file_part(family.first) + "-" +
                             file_part(family.second));
    save(rep, name,
         svg::line_chart(
             family.first + " / " + family.second + ": performance profile",
             "scores normalised per task by the baseline's mean b: 1 + (score "
             "\u2212 b) / |b|; band: 95% stratified bootstrap; dashed: "
             "baseline",
             {panel}, legend));
    rep.profile_files.push_back(name);
  }
}

}  // namespace

void Report::write_figures() {
  assign_colors(*this);
  for (Task &t : tasks) {
    curves_figure(*this, t);
    vmf_figure(*this, t);
    if (t.name == "shooting") actions_figure(*this, t);
  }
  profile_figures(*this);
}

}  // namespace vmfer::host::report
