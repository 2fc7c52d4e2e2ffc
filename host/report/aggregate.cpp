// The statistics the field expects when a claim rests on a few seeds
// (Agarwal et al. 2021; report/robust.hpp has the definitions), for every
// group and over tasks:
//
// - per group, the IQM of its runs' final performance with a 95% bootstrap
//   interval, and against its baseline P(variant > baseline): the chance
//   that a run of the variant ends above a run of the baseline, with its
//   interval (both sets resampled independently);
// - per variant, over the tasks where it has a usable baseline (one whose
//   |mean| is not near 0, as for the improvement), the IQM of the runs'
//   baseline-normalised scores 1 + (score - b) / |b| (b: the baseline's mean
//   on the task, so the baseline's own runs centre on 1) and P(variant >
//   baseline) averaged over those tasks, each with a stratified bootstrap
//   interval (runs resampled within their task).
//
// Each interval draws from its own generator, seeded from the task and
// variant names (as the improvement's bootstrap), so a report is
// reproducible and an interval does not move when other runs are added.
// With 3 seeds per task, floor(3/4) = 0 runs are cut and a task's IQM is its
// mean; pooled over tasks the IQM cuts a quarter of all runs at each end.
#include <algorithm>
#include <cmath>
#include <map>

#include "report/groups.hpp"
#include "report/statistics.hpp"

namespace vmfer::host::report {

namespace {

std::vector<double> final_scores(const Group &g) {
  std::vector<double> out;
  for (const Scored &r : g.runs) out.push_back(r.score);
  return out;
}

const Group *baseline_of(const Task &t, const Variant &v) {
  for (const Group &b : t.groups)
    if (b.variant == Variant{v.algorithm, v.critic, "same"}) return &b;
  return nullptr;
}

/// Whether the task's baseline can normalise: its |mean| above 1% of the
/// largest |mean| of the task (the improvement's rule, statistics.cpp).
bool usable(const Task &t, const Group &base) {
  double scale = 0;
  for (const Group &g : t.groups) scale = std::max(scale, std::fabs(g.mean));
  return std::fabs(base.mean) > 0.01 * scale;
}

void group_statistics(const Task &t, Group &g, int resamples) {
  const std::string who = t.name + "\n" + g.variant.label();
  g.iqm = robust::iqm_interval({final_scores(g)}, resamples,
                               text_seed(who + "\niqm"));
  const Group *base = baseline_of(t, g.variant);
  if (g.variant.baseline() || !base) return;
  g.p_better =
      robust::improvement_interval({final_scores(g)}, {final_scores(*base)},
                                   resamples, text_seed(who + "\np_better"));
}

}  // namespace

void Report::aggregate() {
  const int resamples = int(opt.resamples);
  std::map<Variant, Aggregate> per;
  // The raw final scores of each variant and of its baseline, task by task
  // in the order of Aggregate::tasks, for P(variant > baseline): the
  // per-task normalisation is monotone and leaves it unchanged.
  std::map<Variant, robust::TaskScores> variant_runs, baseline_runs;
  for (Task &t : tasks)
    for (Group &g : t.groups) {
      group_statistics(t, g, resamples);
      const Group *base = baseline_of(t, g.variant);
      if (!base || !usable(t, *base)) continue;
      Aggregate &a = per[g.variant];
      a.variant = g.variant;
      a.tasks.push_back(t.name);
      a.runs += g.runs.size();
      std::vector<double> norm;
      for (const Scored &r : g.runs)
        norm.push_back(1.0 + (r.score - base->mean) / std::fabs(base->mean));
      a.normalised.push_back(norm);
      variant_runs[g.variant].push_back(final_scores(g));
      baseline_runs[g.variant].push_back(final_scores(*base));
    }
  aggregates.clear();
  for (auto &[v, a] : per) {
    std::string who = "(aggregate)\n" + v.label();
    for (const std::string &t : a.tasks) who += "\n" + t;
    a.iqm =
        robust::iqm_interval(a.normalised, resamples, text_seed(who + "\niqm"));
    if (!v.baseline())
      a.p_better = robust::improvement_interval(variant_runs[v],
                                                baseline_runs[v], resamples,
                                                text_seed(who + "\np_better"));
    aggregates.push_back(std::move(a));
  }
}

}  // namespace vmfer::host::report
