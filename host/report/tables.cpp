// The tables of `vmfer report`: per task the final performance of every
// variant against its baseline, the average improvement over tasks, the
// runs not included and the warnings. The same tables go to stdout (plain
// text, aligned) and to report.md (markdown, with the figures and the runs
// pooled); report.csv holds the exact numbers.
#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

#include "core/errors.hpp"
#include "report/format.hpp"
#include "report/groups.hpp"
#include "report/statistics.hpp"

namespace vmfer::host::report {

namespace {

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

/// A task's table: one row per variant.
Table task_table(const Task &t) {
  Table tab;
  tab.head = {"algorithm",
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
    tab.rows.push_back({g.variant.algorithm, g.variant.critic, g.variant.actor,
                        std::to_string(g.runs.size()),
                        fixed(g.mean, d) + " \u00b1 " +
                            (std::isfinite(g.sd) ? fixed(g.sd, d) : "n/a"),
                        improvement_text(g),
                        interval_text(g.lo, g.hi, g.variant.baseline()),
                        g.variant.baseline() ? "-" : share_text(g.share_better),
                        seconds_text(g.cpu), cost_text(g.cost)});
  }
  return tab;
}

/// The average improvement of every variant over the tasks.
Table average_table(const std::vector<Task> &tasks) {
  Table tab;
  tab.head = {"algorithm",        "critic sampler", "actor sampler", "tasks",
              "mean improvement", "95% interval",   "better in",     "over"};
  tab.right = {false, false, false, true, true, true, true, false};
  for (const Average &a : averages(tasks)) {
    std::string over;
    for (std::size_t i = 0; i < a.tasks.size(); ++i)
      over += (i ? ", " : "") + a.tasks[i];
    tab.rows.push_back({a.variant.algorithm, a.variant.critic, a.variant.actor,
                        std::to_string(a.tasks.size()),
                        a.tasks.empty() ? "n/a" : fixed(a.mean, 1) + "%",
                        interval_text(a.lo, a.hi, a.variant.baseline()),
                        a.variant.baseline() ? "-" : share_text(a.share_better),
                        a.tasks.empty() ? "-" : over});
  }
  return tab;
}

/// "0.123 [0.045, 0.210]", or "n/a".
std::string estimate_text(const robust::Interval &i, int decimals) {
  if (!std::isfinite(i.point)) return "n/a";
  return fixed(i.point, decimals) + " [" + fixed(i.lo, decimals) + ", " +
         fixed(i.hi, decimals) + "]";
}

/// Every task's groups: the IQM over seeds and P(variant > baseline).
Table robust_task_table(const std::vector<Task> &tasks) {
  Table tab;
  tab.head = {"task",
              "algorithm",
              "critic sampler",
              "actor sampler",
              "seeds",
              "IQM [95% interval]",
              "P(> baseline) [95% interval]"};
  tab.right = {false, false, false, false, true, true, true};
  for (const Task &t : tasks)
    for (const Group &g : t.groups) {
      const int d = t.goal ? 3 : decimals_for(g.mean);
      tab.rows.push_back(
          {t.name, g.variant.algorithm, g.variant.critic, g.variant.actor,
           std::to_string(g.runs.size()), estimate_text(g.iqm, d),
           g.variant.baseline() ? "-" : estimate_text(g.p_better, 2)});
    }
  return tab;
}

/// Every variant over the tasks with a usable baseline, normalised scores.
Table robust_aggregate_table(const std::vector<Aggregate> &aggregates) {
  Table tab;
  tab.head = {"algorithm",
              "critic sampler",
              "actor sampler",
              "tasks",
              "runs",
              "IQM of normalised scores [95% interval]",
              "P(> baseline) [95% interval]",
              "over"};
  tab.right = {false, false, false, true, true, true, true, false};
  for (const Aggregate &a : aggregates) {
    std::string over;
    for (std::size_t i = 0; i < a.tasks.size(); ++i)
      over += (i ? ", " : "") + a.tasks[i];
    tab.rows.push_back(
        {a.variant.algorithm, a.variant.critic, a.variant.actor,
         std::to_string(a.tasks.size()), std::to_string(a.runs),
         estimate_text(a.iqm, 3),
         a.variant.baseline() ? "-" : estimate_text(a.p_better, 2), over});
  }
  return tab;
}

/// report.md's links to a task's figures.
std::string figure_links(const Task &t) {
  std::ostringstream out;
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
  return out.str();
}

void check_written(const std::ofstream &f, const std::string &file) {
  if (!f) throw RunError(file + ": cannot write: " + std::strerror(errno));
}

}  // namespace

std::string Report::results_text(bool md) const {
  std::ostringstream out;
  auto heading = [&](const std::string &h) {
    out << (md ? "\n## " + md_cell(h) + "\n\n" : "\n" + h + "\n");
  };
  auto table = [&](const Table &t) { out << (md ? markdown(t) : plain(t)); };
  for (const Task &t : tasks) {
    heading(t.name + ": final " + metric_name(t.goal));
    table(task_table(t));
    if (md) out << figure_links(t);
  }
  if (!tasks.empty()) {
    heading("Average improvement over tasks");
    table(average_table(tasks));
  }
  if (!tasks.empty()) {
    heading("IQM and probability of improvement, per task");
    table(robust_task_table(tasks));
  }
  if (!aggregates.empty()) {
    heading("Over tasks, baseline-normalised scores");
    table(robust_aggregate_table(aggregates));
    if (md)
      for (const std::string &f : profile_files)
        out << "\n![performance profile](" << f << ")\n";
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

void Report::write_csv(const std::string &file) const {
  std::ofstream f(file, std::ios::binary);
  f << "task,metric,algorithm,critic_sampler,actor_sampler,seeds,seed_list,"
       "final_mean,final_std,baseline_mean,improvement_pct,note,tasks,"
       "improvement_lo_pct,improvement_hi_pct,share_better,wall_s,cpu_s,"
       "cpu_vs_baseline,iqm,iqm_lo,iqm_hi,p_better,p_better_lo,"
       "p_better_hi\n";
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
      row({t.name,
           t.goal ? "success_rate" : "return",
           g.variant.algorithm,
           g.variant.critic,
           g.variant.actor,
           std::to_string(g.runs.size()),
           seeds,
           exact(g.mean),
           exact(g.sd),
           exact(g.baseline_mean),
           exact(g.improvement),
           g.note == "baseline" ? "baseline" : g.note,
           "",
           exact(g.lo),
           exact(g.hi),
           exact(g.share_better),
           exact(g.wall),
           exact(g.cpu),
           exact(g.cost),
           exact(g.iqm.point),
           exact(g.iqm.lo),
           exact(g.iqm.hi),
           exact(g.p_better.point),
           exact(g.p_better.lo),
           exact(g.p_better.hi)});
    }
  for (const Average &a : averages(tasks)) {
    std::string list;
    for (std::size_t i = 0; i < a.tasks.size(); ++i)
      list += (i ? " " : "") + a.tasks[i];
    // The aggregate of the same variant: the IQM of normalised scores.
    robust::Interval iqm{NAN, NAN, NAN}, p{NAN, NAN, NAN};
    for (const Aggregate &g : aggregates)
      if (g.variant == a.variant) iqm = g.iqm, p = g.p_better;
    row({"(average)",
         "",
         a.variant.algorithm,
         a.variant.critic,
         a.variant.actor,
         "",
         "",
         "",
         "",
         "",
         exact(a.mean),
         a.tasks.empty() ? "no task with an improvement" : list,
         std::to_string(a.tasks.size()),
         exact(a.lo),
         exact(a.hi),
         exact(a.share_better),
         "",
         "",
         "",
         exact(iqm.point),
         exact(iqm.lo),
         exact(iqm.hi),
         exact(p.point),
         exact(p.lo),
         exact(p.hi)});
  }
  check_written(f, file);
}

namespace {

/// The command line that makes this report.
std::string command(const ReportOptions &opt) {
  std::string c = "vmfer report";
  for (const auto &i : opt.inputs) c += " " + shell_word(i);
  c += " --last " + std::to_string(opt.last);
  if (opt.resamples != ReportOptions{}.resamples)
    c += " --resamples " + std::to_string(opt.resamples);
  c += " --out " + shell_word(opt.out);
  return c;
}

}  // namespace

void Report::write_markdown(const std::string &file) const {
  std::ofstream f(file, std::ios::binary);
  f << "# vmfer report\n\n"
    << "Made by `" << command(opt) << "`: " << runs.size() << " run folder"
    << (runs.size() == 1 ? "" : "s") << " found, " << pooled() << " pooled, "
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
       "interval**: percentile bootstrap over seeds ("
    << opt.resamples
    << " resamples of the "
       "variant's and the baseline's seeds, each with replacement), shown "
       "when both have 2 or more seeds; **better in**: the share of those "
       "resamples in which the variant is above the baseline. With few seeds "
       "the bootstrap understates the spread; read it as a guide, not a "
       "test. **CPU per run**: the mean CPU time of a run (train.csv "
       "`cpu_time_s` at its end), and its ratio to the baseline's. **IQM**: "
       "the interquartile mean of the runs' final performance (the lowest "
       "and highest quarter left out; with fewer than 4 runs, the mean); "
       "**P(> baseline)**: the probability that a run of the variant ends "
       "above a run of the baseline (ties count a half). Over tasks, scores "
       "are normalised by the task's baseline mean b as 1 + (score \u2212 "
       "b) / |b|, the IQM pools every run of those tasks and P is averaged "
       "over them; intervals are 95% percentile intervals of a stratified "
       "bootstrap (runs resampled within their task, "
    << opt.resamples
    << " resamples; Agarwal et al., NeurIPS 2021). The performance profile "
       "shows the fraction of runs whose normalised score is above each "
       "value.\n"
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
  check_written(f, file);
}

}  // namespace vmfer::host::report
