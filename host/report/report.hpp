// report/: `vmfer report`, which turns run folders into the paper's table
// and figures.
//
// What it owns, by file:
//   report.hpp/.cpp      the command: options, the steps in order, stdout
//   runs.hpp/.cpp        reading run folders: finding them, config.toml,
//                        their state (status.toml, log.txt), eval.csv and
//                        train.csv, the shooting task's action log
//   csv.hpp/.cpp         the CSV files, read one row at a time: what a
//                        run's files hold (their last rows, steps out of
//                        order, non-finite cells) without keeping each row
//   groups.hpp/.cpp      the model: runs pooled into tasks and variants,
//                        each run's final performance, the runs left out
//   statistics.hpp/.cpp  mean and sd over seeds, the improvement over the
//                        baseline and its bootstrap, averages over tasks,
//                        mean curves (the files read again side by side,
//                        decimated to what a figure shows)
//   robust.hpp/.cpp      aggregate statistics for few seeds (IQM,
//                        probability of improvement, performance profiles)
//   aggregate.cpp        those statistics of every group, and over tasks
//                        on baseline-normalised scores
//   tables.cpp           the tables: stdout, report.md, report.csv (a new
//                        column goes here)
//   figures.cpp          the SVG figures of each task, their colours
//   svg.hpp/.cpp         the SVG writer: line charts, the action chart
//   format.hpp/.cpp      numbers and names as the tables and files write them
//
// It may include core/ and itself only (the build gives it no other part of
// host/); `vmfer sweep` gets this command from main.cpp, never by include.
#pragma once

#include <string>
#include <vector>

namespace vmfer::host {

struct ReportOptions {
  std::vector<std::string> inputs;  ///< run folders, or folders holding them
  std::string out;                  ///< where report.md/.csv and SVGs go
  unsigned last = 5;                ///< evaluations averaged per run
  unsigned resamples = 10000;       ///< bootstrap resamples of every interval
};

/// Writes the report and prints the table. Returns the exit code.
int report_command(const ReportOptions &options);

}  // namespace vmfer::host
