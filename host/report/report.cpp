// `vmfer report`: the paper's Table 1 and learning curves from run folders.
//
// Runs are grouped by task (env.plugin) and variant (algorithm.plugin,
// critic_sampler.plugin, actor_sampler.plugin); seeds are pooled
// (groups.cpp) and every group is scored against its baseline
// (statistics.cpp, which says how). Then the figures are written
// (figures.cpp), report.csv and report.md (tables.cpp), and the tables are
// printed.
#include "report/report.hpp"

#include <cstdio>
#include <filesystem>
#include <string>

#include "core/errors.hpp"
#include "report/groups.hpp"

namespace vmfer::host {

namespace fs = std::filesystem;

int report_command(const ReportOptions &options) {
  ReportOptions opt = options;
  if (opt.out.empty()) opt.out = "report";
  if (opt.last < 1) throw ConfigError("--last must be at least 1");
  if (opt.inputs.empty()) throw ConfigError("give at least one run folder");
  if (opt.resamples < 100 || opt.resamples > 1000000)
    throw ConfigError("--resamples must be 100 to 1000000, not " +
                      std::to_string(opt.resamples));

  report::Report r(opt);
  r.collect();
  r.score();
  r.aggregate();

  std::error_code ec;
  fs::create_directories(opt.out, ec);
  if (ec || !fs::is_directory(opt.out, ec))
    throw RunError(opt.out + ": cannot create the report folder" +
                   (ec ? ": " + ec.message() : std::string()));
  r.write_figures();
  r.write_csv((fs::path(opt.out) / "report.csv").string());
  r.write_markdown((fs::path(opt.out) / "report.md").string());

  const std::size_t pooled = r.pooled();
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
