// `vmfer report` on run folders that are damaged the ways real ones get
// damaged: steps written twice or going back (two processes on one
// folder), non-finite evaluations, seeds with no evaluation step in
// common, and an eval.csv far longer than a figure can show.
#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "../../support/process.hpp"
#include "report/statistics.hpp"

using vmfer::test::Result;
using vmfer::test::run;
using vmfer::test::sh;
using vmfer::test::slurp;
using vmfer::test::TempDir;
namespace fs = std::filesystem;

namespace {

const std::string kExe = VMFER_EXE;
const char *kEvalHeader =
    "step,return_mean,return_std,return_min,return_max,length_mean,"
    "episodes,success_rate,wall_time_s\n";

void write(const fs::path &file, const std::string &text) {
  fs::create_directories(file.parent_path());
  std::ofstream(file, std::ios::binary) << text;
}

/// An eval.csv row at `step` with return `value` (written as given).
std::string eval_row(long step, const std::string &value) {
  return std::to_string(step) + "," + value + ",1,0,0,200,10,,1\n";
}

/// A finished td3 run on hopper: config.toml, status.toml, eval.csv with
/// returns `values` at steps first, first + 1000, ..., and a train.csv.
void make_run(const fs::path &dir, int seed,
              const std::vector<std::string> &values, long first = 1000,
              const std::string &actor = "same") {
  write(dir / "config.toml",
        "[env]\nplugin = \"hopper\"\n[algorithm]\nplugin = \"td3\"\n"
        "[actor_sampler]\nplugin = \"" +
            actor + "\"\n[run]\nseed = " + std::to_string(seed) + "\n");
  write(dir / "status.toml", "state = \"finished\"\nstep = 7000\n");
  std::string eval = kEvalHeader, train = "step,wall_time_s,cpu_time_s\n";
  for (std::size_t i = 0; i < values.size(); ++i) {
    const long step = first + long(i) * 1000;
    eval += eval_row(step, values[i]);
    train += std::to_string(step) + "," + std::to_string(i + 1) + "," +
             std::to_string(i + 1) + "\n";
  }
  write(dir / "eval.csv", eval);
  write(dir / "train.csv", train);
}

const std::vector<std::string> kSeven = {"1", "2", "3", "4", "5", "6", "7"};

Result report(const fs::path &runs, const fs::path &out) {
  return run(sh(kExe) + " report " + sh(runs.string()) + " --out " +
             sh(out.string()));
}

/// The final_mean of the hopper baseline row of report.csv.
std::string final_mean(const fs::path &csv) {
  std::istringstream in(slurp(csv.string()));
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line))
    if (line.rfind("hopper,return,td3,uniform,same,", 0) == 0) {
      std::vector<std::string> cells;
      std::stringstream cs(line);
      for (std::string c; std::getline(cs, c, ',');) cells.push_back(c);
      return cells.at(7);
    }
  return "";
}

}  // namespace

TEST_CASE("steps that repeat or go back leave the run out, naming file:line",
          "[report]") {
  TempDir tmp;
  const fs::path root = tmp.path / "runs";
  make_run(root / "good", 0, kSeven);
  // eval.csv: step 5000 twice (lines 6 and 7), as two trainers wrote it.
  make_run(root / "twice", 1, kSeven);
  std::string eval = kEvalHeader;
  for (long s : {1000, 2000, 3000, 4000, 5000, 5000, 6000})
    eval += eval_row(s, "1000");
  write(root / "twice" / "eval.csv", eval);
  // train.csv going back from 3000 to 2500 on line 5.
  make_run(root / "back", 2, kSeven);
  write(root / "back" / "train.csv",
        "step,wall_time_s,cpu_time_s\n1000,1,1\n2000,2,2\n3000,3,3\n"
        "2500,4,4\n");
  const Result r = report(root, tmp.path / "rep");
  INFO(r.out << r.err);
  REQUIRE(r.code == 0);
  CHECK_THAT(r.out, Catch::Contains("Runs not included (2)"));
  CHECK_THAT(r.out, Catch::Contains("steps out of order"));
  CHECK_THAT(r.out,
             Catch::Contains("twice/eval.csv:7: step 5000 again (line 6 has "
                             "5000); two processes wrote this run folder at "
                             "once?"));
  CHECK_THAT(r.out, Catch::Contains("back/train.csv:5: step 2500 after 3000 "
                                    "(line 4): the steps go back"));
  // Only the good run is pooled: the mean of 3..7.
  CHECK(final_mean(tmp.path / "rep" / "report.csv") == "5");
}

TEST_CASE("non-finite evaluations are named with file:line, the run left out",
          "[report]") {
  TempDir tmp;
  const fs::path root = tmp.path / "runs";
  make_run(root / "good", 0, kSeven);
  // A NaN in one row, and an infinite final evaluation: scored from the
  // other rows they would end at 5 and 6 (another evaluation's values).
  make_run(root / "nan", 1, {"1", "2", "nan", "4", "5", "6", "7"});
  make_run(root / "inf", 2, {"1", "2", "3", "4", "5", "6", "inf"});
  make_run(root / "two", 3, {"-inf", "2", "3", "4", "5", "", "7"});
  const Result r = report(root, tmp.path / "rep");
  INFO(r.out << r.err);
  REQUIRE(r.code == 0);
  CHECK_THAT(r.out, Catch::Contains("Runs not included (3)"));
  CHECK_THAT(r.out, Catch::Contains("non-finite"));
  CHECK_THAT(r.out, Catch::Contains("nan/eval.csv:4: return_mean is 'nan'; "
                                    "a run with a non-finite evaluation is "
                                    "not scored"));
  CHECK_THAT(r.out, Catch::Contains("inf/eval.csv:8: return_mean is 'inf'"));
  CHECK_THAT(r.out, Catch::Contains("two/eval.csv:2: return_mean is '-inf' "
                                    "(and in 1 more row)"));
  CHECK_THAT(r.out, !Catch::Contains("only 3 evaluations"));
  CHECK(final_mean(tmp.path / "rep" / "report.csv") == "5");
}

TEST_CASE("seeds with no evaluation step in common are named in both places",
          "[report]") {
  TempDir tmp;
  const fs::path root = tmp.path / "runs";
  make_run(root / "a", 0, kSeven, 1000);
  make_run(root / "b", 1, kSeven, 1500);  // steps 1500, 2500, ...
  const Result r = report(root, tmp.path / "rep");
  INFO(r.out << r.err);
  REQUIRE(r.code == 0);
  // The table pools both seeds ...
  CHECK_THAT(r.out, Catch::Contains("Runs not included (0)"));
  CHECK(final_mean(tmp.path / "rep" / "report.csv") == "5");
  // ... the warning says the figure has no curve of them, naming the runs
  CHECK_THAT(r.out,
             Catch::Contains("hopper td3 / uniform / same: the runs have no "
                             "evaluation step in common (") &&
                 Catch::Contains("runs/a, ") && Catch::Contains("runs/b)") &&
                 Catch::Contains("the table pools their final performance"));
  // ... and so does the figure, instead of a bare "no data".
  const std::string svg = slurp(tmp / "rep/curves-hopper.svg");
  CHECK_THAT(svg, Catch::Contains("no evaluation step common to all seeds"));
  CHECK_THAT(svg, Catch::Contains("no evaluation step in common, no curve"));
  CHECK_THAT(svg, !Catch::Contains(">no data<"));
}

TEST_CASE("a curve is decimated to the figure, its lowest and highest kept",
          "[report]") {
  using vmfer::host::report::Curve;
  using vmfer::host::report::Decimator;
  using vmfer::host::report::kCurveColumns;
  SECTION("a short curve is kept whole") {
    Decimator d(0, 6, kCurveColumns);
    for (int i = 0; i <= 6; ++i) d.add(i, i * i, NAN, NAN);
    Curve c;
    d.finish(c, false);
    CHECK(c.x.size() == 7);
    CHECK(c.mean.back() == 36);
    CHECK(c.lo.empty());
  }
  SECTION("200000 points: at most two per column, the extremes kept") {
    const int n = 200000;
    Decimator d(1, n, kCurveColumns);
    for (int i = 1; i <= n; ++i) {
      double m = std::sin(i / 900.0);
      if (i == 54321) m = -100;
      if (i == 123457) m = 100;
      d.add(i, m, m - 0.5, m + (i == 99999 ? 50 : 0.5));
    }
    Curve c;
    d.finish(c, true);
    CHECK(c.x.size() <= 2 * kCurveColumns);
    CHECK(c.x.size() > kCurveColumns);
    bool low = false, high = false, band = false;
    for (std::size_t i = 0; i < c.x.size(); ++i) {
      low = low || (c.x[i] == 54321 && c.mean[i] == -100);
      high = high || (c.x[i] == 123457 && c.mean[i] == 100);
      band = band || c.hi[i] > 50;
      if (i) CHECK(c.x[i] > c.x[i - 1]);
    }
    CHECK(low);
    CHECK(high);
    CHECK(band);  // the column's highest band edge, wherever it was
  }
}

TEST_CASE("a 200000-row eval.csv gives a figure of bounded size", "[report]") {
  TempDir tmp;
  const fs::path dir = tmp.path / "runs" / "long";
  make_run(dir, 0, kSeven);
  std::string eval = kEvalHeader;
  for (long i = 1; i <= 200000; ++i) {
    long v = long(1000 * std::sin(double(i) / 5000.0));
    if (i == 54321) v = -100000;
    if (i == 123457) v = 100000;
    eval += eval_row(i * 10, std::to_string(v));
  }
  write(dir / "eval.csv", eval);
  const Result r = report(tmp.path / "runs", tmp.path / "rep");
  INFO(r.out << r.err);
  REQUIRE(r.code == 0);
  const std::string svg = slurp(tmp / "rep/curves-hopper.svg");
  // 200000 points would be about 3 MB; the figure keeps two per column.
  CHECK(svg.size() < 100000);
  // The lowest and highest evaluations are in the figure: the axis spans
  // them.
  CHECK_THAT(svg, Catch::Contains(">100k</text>"));
  CHECK_THAT(svg, Catch::Contains(">-100k</text>"));
  CHECK_THAT(r.out, Catch::Contains("1 pooled"));
}
