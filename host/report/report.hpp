// `vmfer report`: turns run folders into the paper's table and figures.
#pragma once

#include <string>
#include <vector>

namespace vmfer::host {

struct ReportOptions {
  std::vector<std::string> inputs;  ///< run folders, or folders holding them
  std::string out;                  ///< where report.md/.csv and SVGs go
  unsigned last = 5;                ///< evaluations averaged per run
};

/// Writes the report and prints the table. Returns the exit code.
int report_command(const ReportOptions &options);

}  // namespace vmfer::host
