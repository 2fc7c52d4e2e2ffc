// Pooling: the finished runs of each task grouped by variant, each run
// scored by the mean of its last N evaluations; the runs that cannot be
// pooled are listed with the reason.
#include "report/groups.hpp"

#include <algorithm>
#include <utility>

#include "report/statistics.hpp"

namespace vmfer::host::report {

namespace {

/// Adds run r to its group of task t, scored by its last evaluations, or
/// lists it as excluded when it has none usable.
void pool_run(Report &rep, const Task &t, const Run *r,
              std::map<Variant, Group> &groups) {
  const std::string &name = t.name;
  if (t.goal && !r->goal) {
    rep.excluded.push_back(
        {r->dir, "unusable",
         "eval.csv has no success_rate, other runs of " + name + " have"});
    return;
  }
  // A non-finite evaluation (a diverged policy, or a broken file) leaves
  // the run out: scored from its other rows it would report a number the
  // run did not reach, or another evaluation's as its final one.
  const char *metric = metric_column(t.goal);
  const int c = r->eval.column(metric);
  if (c < 0) {
    rep.excluded.push_back(
        {r->dir, "unusable",
         std::string("eval.csv has no ") + metric + " values"});
    return;
  }
  if (const NonFinite &bad = r->eval.non_finite[std::size_t(c)]; bad.count) {
    rep.excluded.push_back(
        {r->dir, "non-finite",
         r->eval.path + ":" + std::to_string(bad.line) + ": " + metric +
             " is " +
             (bad.text.empty() ? "empty" : "'" + clip(bad.text) + "'") +
             (bad.count > 1 ? " (and in " + std::to_string(bad.count - 1) +
                                  " more row" + (bad.count > 2 ? "s" : "") + ")"
                            : std::string()) +
             "; a run with a non-finite evaluation is not scored"});
    return;
  }
  const std::vector<double> v = r->eval.last(metric, rep.opt.last);
  const unsigned last = rep.opt.last;
  const std::size_t n = std::min<std::size_t>(last, v.size());
  const std::vector<double> tail(v.end() - std::ptrdiff_t(n), v.end());
  Group &g = groups[Variant{r->algorithm, r->critic, r->actor}];
  g.task = name;
  g.variant = Variant{r->algorithm, r->critic, r->actor};
  g.runs.push_back({r, mean_of(tail), n});
  if (n < last)
    rep.warnings.push_back(r->dir + ": only " + std::to_string(n) +
                           " evaluation" + (n == 1 ? "" : "s") + " (--last " +
                           std::to_string(last) +
                           "); its final performance averages those");
  if (!r->train_problem.empty())
    rep.warnings.push_back(r->train_problem +
                           " (train.csv: no vMF diagnostics from this run; "
                           "its evaluations are used)");
}

}  // namespace

void Report::collect() {
  for (const std::string &dir : find_run_folders(opt.inputs))
    runs.push_back(read_run(dir, opt.last));

  // Pooled candidates by task; the task is a goal task when any of its
  // finished runs has success rates.
  std::map<std::string, std::vector<const Run *>> by_task;
  for (const Run &r : runs) {
    if (r.state != State::Finished) {
      excluded.push_back({r.dir, state_name(r.state), r.detail});
      continue;
    }
    by_task[r.task].push_back(&r);
  }
  for (auto &[name, list] : by_task) {
    Task t;
    t.name = name;
    for (const Run *r : list) t.goal = t.goal || r->goal;
    std::map<Variant, Group> groups;
    for (const Run *r : list) pool_run(*this, t, r, groups);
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
}

std::size_t Report::pooled() const {
  std::size_t n = 0;
  for (const Task &t : tasks)
    for (const Group &g : t.groups) n += g.runs.size();
  return n;
}

}  // namespace vmfer::host::report
