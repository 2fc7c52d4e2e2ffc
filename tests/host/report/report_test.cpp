// `vmfer report` on fixtures of run folders with known evaluations: the
// numbers of report.csv against values worked out by hand, the runs that are
// listed instead of pooled, and every SVG parsed as XML with its lines
// counted.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "../../support/process.hpp"
#include "report/svg.hpp"

using vmfer::test::Result;
using vmfer::test::run;
using vmfer::test::sh;
using vmfer::test::slurp;
using vmfer::test::TempDir;
namespace fs = std::filesystem;

namespace {

const std::string kExe = VMFER_EXE;
const std::string kPython =
    VMFER_PYTHON;  // checks the SVGs with its XML parser

Result report(const std::string &args) {
  return run(sh(kExe) + " report " + args);
}

void write(const fs::path &file, const std::string &text) {
  fs::create_directories(file.parent_path());
  std::ofstream(file, std::ios::binary) << text;
}

struct Spec {
  std::string task = "hopper", algorithm = "td3", critic = "uniform",
              actor = "same";
  int seed = 0;
  double final = 0;   ///< the mean of the last five evaluations
  bool goal = false;  ///< final is a success rate; returns stay at -50
  std::string status = "finished";  ///< "" = no status.toml (older runs)
  std::string log = "info: finished after 7000 steps in 0:01\n";
  std::string env_extra;        ///< more lines of [env]
  std::string algorithm_extra;  ///< more lines of [algorithm]
  int eval_episodes = 10, warmup_steps = 1000;
  bool vmf_columns = false;  ///< train.csv gets actor_sampler/ diagnostics
  std::string vmf_part = "actor_sampler";
  bool train_csv = true;
};

/// A TOML basic string.
std::string quote(const std::string &s) {
  std::string q = "\"";
  for (char c : s)
    q += c == '"' || c == '\\' ? std::string("\\") + c : std::string(1, c);
  return q + "\"";
}

/// Seven evaluations at steps 1000..7000: two far-off ones (1e4; for goal
/// tasks 0.99), then final - 2d, final - d, final, final + d, final + 2d
/// (d = 1, or 0.01 for success rates), so the last five average to final.
void make_run(const fs::path &dir, const Spec &s) {
  std::ostringstream c;
  c << "# Resolved configuration of this run (every default filled in).\n"
    << "# Source: test fixture\n\nplugin_paths = []\n\n"
    << "[actor_sampler]\nplugin = " << quote(s.actor) << "\n\n"
    << "[algorithm]\nplugin = " << quote(s.algorithm) << "\n"
    << s.algorithm_extra << "\n"
    << "[critic_sampler]\nplugin = " << quote(s.critic) << "\n\n"
    << "[env]\nplugin = " << quote(s.task) << "\n"
    << s.env_extra << "\n"
    << "[run]\neval_episodes = " << s.eval_episodes << "\nseed = " << s.seed
    << "\nsteps = 7000\nwarmup_steps = " << s.warmup_steps << "\n";
  write(dir / "config.toml", c.str());
  std::ostringstream e;
  e << "step,return_mean,return_std,return_min,return_max,length_mean,"
       "episodes,success_rate,wall_time_s\n";
  const double d = s.goal ? 0.01 : 1;
  const double far = s.goal ? 0.99 : 1e4;
  const double v[7] = {far,     far,         s.final - 2 * d, s.final - d,
                       s.final, s.final + d, s.final + 2 * d};
  for (int i = 0; i < 7; ++i) {
    e << (i + 1) * 1000 << ",";
    if (s.goal)
      e << "-50,1,-51,-49,50,10," << v[i];
    else
      e << v[i] << ",1," << v[i] - 1 << "," << v[i] + 1 << ",200,10,";
    e << "," << i + 0.5 << "\n";
  }
  write(dir / "eval.csv", e.str());
  if (s.train_csv) {
    std::ostringstream t;
    const std::string p = s.vmf_part + "/";
    t << "step,wall_time_s,cpu_time_s,steps_per_s,updates,episodes,"
         "episode_return_mean,algorithm/critic_loss";
    if (s.vmf_columns)
      t << "," << p << "kappa_mean," << p << "kappa_min," << p << "r_mean," << p
        << "ess_frac";
    t << "\n";
    for (int i = 1; i <= 7; ++i) {
      // CPU time: the vMF variants cost 1.5 times the baseline's.
      const double cpu = s.actor == "same" ? i : 1.5 * i;
      t << i * 1000 << "," << i << "," << cpu << ",1000," << i * 1000 << ",5,"
        << -i << "," << 1.0 / i;
      if (s.vmf_columns) {
        if (i == 1)
          t << ",,,,";  // warm-up: no actor batches yet
        else
          t << "," << 0.5 + 0.01 * i << ",0.1," << 0.6 + 0.01 * s.seed << ","
            << 0.9;
      }
      t << "\n";
    }
    write(dir / "train.csv", t.str());
  }
  write(dir / "log.txt", s.log);
  if (!s.status.empty())
    write(dir / "status.toml",
          "state = \"" + s.status + "\"\nstep = 7000\nsteps = 7000\n");
}

/// report.csv as rows of named string cells.
std::vector<std::map<std::string, std::string>> read_report(
    const std::string &file) {
  std::ifstream f(file);
  std::vector<std::map<std::string, std::string>> rows;
  std::string line;
  auto cells = [](const std::string &l) {  // RFC 4180 quoting, one line
    std::vector<std::string> out(1);
    bool quoted = false;
    for (std::size_t i = 0; i < l.size(); ++i) {
      if (quoted && l[i] == '"' && i + 1 < l.size() && l[i + 1] == '"')
        out.back() += l[++i];
      else if (l[i] == '"')
        quoted = !quoted;
      else if (l[i] == ',' && !quoted)
        out.emplace_back();
      else
        out.back() += l[i];
    }
    return out;
  };
  std::getline(f, line);
  const std::vector<std::string> head = cells(line);
  while (std::getline(f, line)) {
    const std::vector<std::string> c = cells(line);
    REQUIRE(c.size() == head.size());
    std::map<std::string, std::string> row;
    for (std::size_t i = 0; i < c.size(); ++i) row[head[i]] = c[i];
    rows.push_back(row);
  }
  return rows;
}

const std::map<std::string, std::string> &find(
    const std::vector<std::map<std::string, std::string>> &rows,
    const std::string &task, const std::string &actor,
    const std::string &critic = "uniform") {
  for (const auto &r : rows)
    if (r.at("task") == task && r.at("actor_sampler") == actor &&
        r.at("critic_sampler") == critic)
      return r;
  FAIL("no row for " << task << " / " << critic << " / " << actor);
  return rows.front();
}

double number(const std::map<std::string, std::string> &row,
              const std::string &key) {
  const std::string &v = row.at(key);
  INFO(key << " = '" << v << "'");
  REQUIRE(!v.empty());
  return std::stod(v);
}

/// Parses every SVG of a folder with python3's XML parser; per file, the
/// number of elements of each class. The parse fails the test if any file
/// is not well-formed.
std::map<std::string, std::map<std::string, int>> svg_classes(
    const std::string &folder) {
  const std::string script =
      "import sys, glob, os, xml.etree.ElementTree as ET\n"
      "for f in sorted(glob.glob(os.path.join(sys.argv[1], '*.svg'))):\n"
      "    root = ET.parse(f).getroot()\n"
      "    assert root.tag == '{http://www.w3.org/2000/svg}svg', f\n"
      "    n = {}\n"
      "    for e in root.iter():\n"
      "        c = e.get('class')\n"
      "        if c: n[c] = n.get(c, 0) + 1\n"
      "    print(os.path.basename(f), *[k + '=' + str(v) for k, v in "
      "sorted(n.items())])\n";
  const Result r = run(sh(kPython) + " -c " + sh(script) + " " + sh(folder));
  INFO(r.err);
  REQUIRE(r.code == 0);
  std::map<std::string, std::map<std::string, int>> out;
  std::istringstream lines(r.out);
  std::string line;
  while (std::getline(lines, line)) {
    std::istringstream words(line);
    std::string file, kv;
    words >> file;
    auto &counts = out[file];
    while (words >> kv) {
      const auto eq = kv.find('=');
      counts[kv.substr(0, eq)] = std::stoi(kv.substr(eq + 1));
    }
  }
  return out;
}

int count(const std::map<std::string, std::map<std::string, int>> &svgs,
          const std::string &file, const std::string &cls) {
  const auto f = svgs.find(file);
  if (f == svgs.end()) FAIL("no figure " << file);
  const auto c = f->second.find(cls);
  return c == f->second.end() ? 0 : c->second;
}

/// The main fixture: four tasks, a baseline and two vMF variants, 1-3 seeds,
/// runs that must not be pooled.
void make_fixture(const fs::path &root) {
  auto run_dir = [&](const Spec &s, const std::string &suffix = "") {
    return root / s.task /
           (s.critic + "-" + s.actor + "-s" + std::to_string(s.seed) + suffix);
  };
  auto add = [&](Spec s) { make_run(run_dir(s), s); };
  // hopper: returns 1000/1100/1200, 1200/1300/1400, 1400/1600.
  for (int i = 0; i < 3; ++i) {
    Spec b;
    b.seed = i;
    b.final = 1000 + 100 * i;
    add(b);
    Spec r = b;
    r.actor = "vmf-rank";
    r.final = 1200 + 100 * i;
    r.vmf_columns = true;
    add(r);
  }
  for (int i = 0; i < 2; ++i) {
    Spec u;
    u.actor = "vmf-uncertainty";
    u.seed = i;
    u.final = 1400 + 200 * i;
    u.vmf_columns = true;
    add(u);
  }
  {
    Spec failed;  // would pull the mean far up if it were pooled
    failed.actor = "vmf-uncertainty";
    failed.seed = 2;
    failed.final = 1e6;
    failed.status = "failed";
    add(failed);
    write(run_dir(failed) / "status.toml",
          "state = \"failed\"\nstep = 4000\nsteps = 7000\n"
          "message = \"td3: non-finite critic loss\"\n");
    Spec running = failed;
    running.seed = 3;
    running.status = "running";
    add(running);
    Spec bad;  // eval.csv with a cell that is not a number on line 3
    bad.actor = "vmf-rank";
    bad.seed = 3;
    bad.final = 1e6;
    add(bad);
    write(run_dir(bad) / "eval.csv",
          "step,return_mean,return_std,return_min,return_max,length_mean,"
          "episodes,success_rate,wall_time_s\n"
          "1000,1000000,1,0,0,200,10,,0.5\n"
          "2000,abc,1,0,0,200,10,,1.5\n");
  }
  // pendulum: negative returns -1000/-1200, -500/-700, -1200/-1400.
  for (int i = 0; i < 2; ++i) {
    Spec b;
    b.task = "pendulum";
    b.seed = i;
    b.final = -1000 - 200 * i;
    add(b);
    Spec r = b;
    r.actor = "vmf-rank";
    r.final = -500 - 200 * i;
    r.vmf_columns = true;
    add(r);
    Spec u = b;
    u.actor = "vmf-uncertainty";
    u.final = -1200 - 200 * i;
    u.vmf_columns = true;
    add(u);
  }
  // reach (goal task): success rates 0.2/0.4 and 0.5/0.7; the seed-1
  // baseline is an older run (no status.toml, finished per log.txt), the
  // seed-2 vMF run an older unfinished one.
  for (int i = 0; i < 2; ++i) {
    Spec b;
    b.task = "reach";
    b.goal = true;
    b.seed = i;
    b.final = 0.2 + 0.2 * i;
    if (i == 1) b.status = "";
    add(b);
    Spec u = b;
    u.status = "finished";
    u.actor = "vmf-uncertainty";
    u.final = 0.5 + 0.2 * i;
    add(u);
  }
  {
    Spec old;
    old.task = "reach";
    old.goal = true;
    old.actor = "vmf-uncertainty";
    old.seed = 2;
    old.final = 0.97;
    old.status = "";
    old.log = "info: training td3 on reach for 7000 steps\n";
    add(old);
  }
  // flat: a baseline at 0 (no percentage), one seed each; an interrupted run.
  {
    Spec b;
    b.task = "flat";
    b.final = 0;
    add(b);
    Spec r = b;
    r.actor = "vmf-rank";
    r.final = 5;
    r.train_csv = false;
    add(r);
    Spec u = b;
    u.actor = "vmf-uncertainty";
    u.final = 1e6;
    u.status = "interrupted";
    add(u);
  }
}

}  // namespace

TEST_CASE("report pools finished seeds and computes Table 1 by hand",
          "[report]") {
  TempDir tmp;
  make_fixture(tmp.path / "runs");
  const std::string out = tmp / "rep";
  const Result r = report(sh(tmp / "runs") + " --out " + sh(out));
  INFO(r.out << r.err);
  REQUIRE(r.code == 0);
  const auto rows = read_report(out + "/report.csv");

  // hopper: baseline (1000 + 1100 + 1200) / 3 = 1100, sample sd 100.
  const auto &hb = find(rows, "hopper", "same");
  CHECK(hb.at("metric") == "return");
  CHECK(hb.at("seeds") == "3");
  CHECK(hb.at("seed_list") == "0 1 2");
  CHECK(number(hb, "final_mean") == Approx(1100));
  CHECK(number(hb, "final_std") == Approx(100));
  CHECK(number(hb, "improvement_pct") == Approx(100));
  // vmf-rank: 1300 (the unreadable seed 3 is not pooled);
  // 100 * (1 + (1300 - 1100) / 1100) = 118.1818...
  const auto &hr = find(rows, "hopper", "vmf-rank");
  CHECK(hr.at("seeds") == "3");
  CHECK(number(hr, "final_mean") == Approx(1300));
  CHECK(number(hr, "final_std") == Approx(100));
  CHECK(number(hr, "baseline_mean") == Approx(1100));
  CHECK(number(hr, "improvement_pct") == Approx(118.181818));
  // vmf-uncertainty: (1400 + 1600) / 2 = 1500, sd sqrt(2 * 100^2) = 141.42;
  // the failed and the running run are left out.
  // 100 * (1 + 400 / 1100) = 136.3636...
  const auto &hu = find(rows, "hopper", "vmf-uncertainty");
  CHECK(hu.at("seeds") == "2");
  CHECK(hu.at("seed_list") == "0 1");
  CHECK(number(hu, "final_mean") == Approx(1500));
  CHECK(number(hu, "final_std") == Approx(141.421356));
  CHECK(number(hu, "improvement_pct") == Approx(136.363636));

  // Bootstrap intervals over seeds. Every resampled mean lies between the
  // group's smallest and largest score, so vmf-rank's improvement lies in
  // [1200 / 1200, 1400 / 1000] = [100%, 140%] and vmf-uncertainty's in
  // [1400 / 1200, 1600 / 1000] = [116.7%, 160%], around the point values.
  CHECK(number(hr, "improvement_lo_pct") >= 100.0);
  CHECK(number(hr, "improvement_lo_pct") < 118.181818);
  CHECK(number(hr, "improvement_hi_pct") > 118.181818);
  CHECK(number(hr, "improvement_hi_pct") <= 140.0);
  CHECK(number(hr, "share_better") > 0.99);  // equal only at 1200 vs 1200
  CHECK(number(hu, "improvement_lo_pct") >= 116.666666);
  CHECK(number(hu, "improvement_hi_pct") <= 160.0);
  CHECK(number(hu, "improvement_lo_pct") < number(hu, "improvement_hi_pct"));
  CHECK(number(hu, "share_better") == 1.0);
  // A negative baseline: pendulum's vmf-rank (-700..-500 against
  // -1200..-1000) lies in [100 (1 + 300 / 1000), 100 (1 + 700 / 1200)] =
  // [130%, 158.3%]. A baseline has no interval.
  const auto &pr = find(rows, "pendulum", "vmf-rank");
  CHECK(number(pr, "improvement_lo_pct") >= 130.0);
  CHECK(number(pr, "improvement_hi_pct") <= 158.333334);
  CHECK(number(pr, "share_better") == 1.0);
  CHECK(hb.at("improvement_lo_pct").empty());
  // The cost: train.csv's last wall and CPU time, and the CPU ratio.
  CHECK(number(hb, "wall_s") == Approx(7));
  CHECK(number(hb, "cpu_s") == Approx(7));
  CHECK(number(hb, "cpu_vs_baseline") == Approx(1));
  CHECK(number(hr, "cpu_s") == Approx(10.5));
  CHECK(number(hr, "cpu_vs_baseline") == Approx(1.5));

  // IQM and probability of improvement. With 3 seeds no run is cut and the
  // IQM is the mean. P(vmf-rank > baseline) on hopper: of the 9 pairs of
  // {1200, 1300, 1400} against {1000, 1100, 1200} all are above but
  // 1200 = 1200 (a half): 8.5 / 9. vmf-uncertainty {1400, 1600}: 1.
  CHECK(number(hb, "iqm") == Approx(1100));
  CHECK(number(hr, "iqm") == Approx(1300));
  CHECK(number(hb, "iqm_lo") >= 1000.0);
  CHECK(number(hb, "iqm_hi") <= 1200.0);
  CHECK(hb.at("p_better").empty());
  CHECK(number(hr, "p_better") == Approx(8.5 / 9));
  CHECK(number(hr, "p_better_lo") <= number(hr, "p_better"));
  CHECK(number(hr, "p_better_hi") == 1.0);
  CHECK(number(hu, "p_better") == 1.0);
  CHECK(number(hu, "p_better_lo") == 1.0);  // disjoint sets: always 1
  CHECK(number(pr, "p_better") == 1.0);

  // pendulum, negative returns: baseline (-1000 - 1200) / 2 = -1100.
  // vmf-rank -600: 100 * (1 + (-600 + 1100) / 1100) = 145.4545...
  // vmf-uncertainty -1300: 100 * (1 + (-1300 + 1100) / 1100) = 81.8181...
  CHECK(number(find(rows, "pendulum", "same"), "final_mean") == Approx(-1100));
  CHECK(number(find(rows, "pendulum", "vmf-rank"), "improvement_pct") ==
        Approx(145.454545));
  CHECK(number(find(rows, "pendulum", "vmf-uncertainty"), "improvement_pct") ==
        Approx(81.818181));

  // reach reports success rates (returns are -50 everywhere):
  // baseline (0.2 + 0.4) / 2 = 0.3 (seed 1 has no status.toml but finished),
  // vMF (0.5 + 0.7) / 2 = 0.6 (the unfinished seed 2 is left out):
  // 100 * (1 + 0.3 / 0.3) = 200.
  const auto &gb = find(rows, "reach", "same");
  CHECK(gb.at("metric") == "success_rate");
  CHECK(gb.at("seeds") == "2");
  CHECK(number(gb, "final_mean") == Approx(0.3));
  const auto &gu = find(rows, "reach", "vmf-uncertainty");
  CHECK(gu.at("seeds") == "2");
  CHECK(number(gu, "final_mean") == Approx(0.6));
  CHECK(number(gu, "final_std") == Approx(0.141421356));
  CHECK(number(gu, "improvement_pct") == Approx(200));

  // flat: a baseline of 0 gives no percentage; one seed has no sd.
  const auto &fr = find(rows, "flat", "vmf-rank");
  CHECK(number(fr, "final_mean") == Approx(5));
  CHECK(fr.at("final_std").empty());
  CHECK(fr.at("improvement_pct").empty());
  CHECK(fr.at("note") == "baseline near 0");

  // Averages over tasks (flat has none for vmf-rank):
  // vmf-rank: (118.1818 + 145.4545) / 2 = 131.8181...
  // vmf-uncertainty: (136.3636 + 81.8182 + 200) / 3 = 139.3939...
  const auto &ar = find(rows, "(average)", "vmf-rank");
  CHECK(ar.at("tasks") == "2");
  CHECK(number(ar, "improvement_pct") == Approx(131.818181));
  const auto &au = find(rows, "(average)", "vmf-uncertainty");
  CHECK(au.at("tasks") == "3");
  CHECK(number(au, "improvement_pct") == Approx(139.393939));
  CHECK(number(find(rows, "(average)", "same"), "improvement_pct") ==
        Approx(100));
  CHECK(find(rows, "(average)", "same").at("tasks") == "4");
  CHECK(rows.size() == 10 + 3);  // groups, then averages
  // The aggregate of normalised scores 1 + (score - b) / |b|: vmf-rank's
  // hopper runs {1200, 1300, 1400} (b = 1100) give {1.0909, 1.1818,
  // 1.2727}, its pendulum runs {-500, -700} (b = -1100) {1.5455, 1.3636};
  // the IQM of the 5 cuts one at each end: (1.1818 + 1.2727 + 1.3636) / 3 =
  // 14 / 11. P over the two tasks: (8.5 / 9 + 1) / 2.
  CHECK(number(ar, "iqm") == Approx(14.0 / 11.0));
  CHECK(number(ar, "p_better") == Approx((8.5 / 9 + 1) / 2));
  CHECK(number(ar, "iqm_lo") < number(ar, "iqm"));
  CHECK(number(ar, "iqm_hi") > number(ar, "iqm"));
  // The average's interval comes from the tasks' resamples: vmf-rank's
  // lies in [(100 + 130) / 2, (140 + 158.3) / 2] = [115%, 149.2%]. flat
  // has no interval (its baseline is near 0) and no improvement either.
  CHECK(number(ar, "improvement_lo_pct") >= 115.0);
  CHECK(number(ar, "improvement_lo_pct") < 131.818181);
  CHECK(number(ar, "improvement_hi_pct") > 131.818181);
  CHECK(number(ar, "improvement_hi_pct") <= 149.166667);
  CHECK(find(rows, "flat", "vmf-rank").at("improvement_lo_pct").empty());

  // The runs left out, in the printed output and in report.md.
  const std::string md = slurp(out + "/report.md");
  for (const std::string &text : {r.out, md}) {
    CHECK(text.find("Runs not included (5)") != std::string::npos);
    CHECK(text.find("vmf-uncertainty-s2") != std::string::npos);  // failed
    CHECK(text.find("non-finite critic loss") != std::string::npos);
    CHECK(text.find("vmf-uncertainty-s3") != std::string::npos);  // running
    CHECK(text.find("vmf-rank-s3") != std::string::npos);         // unreadable
    CHECK(text.find("interrupted") != std::string::npos);
    CHECK(text.find("unfinished") != std::string::npos);
  }
  CHECK(r.out.find("eval.csv:3: column 'return_mean': 'abc' is not a number") !=
        std::string::npos);
  CHECK(r.out.find("118.2%") != std::string::npos);
  CHECK(md.find("![hopper: learning curves](curves-hopper.svg)") !=
        std::string::npos);

  // Figures: one curve per variant (a band when it has 2+ seeds); vMF
  // diagnostics for the tasks whose runs logged them, 3 panels each.
  const auto svgs = svg_classes(out);
  CHECK(svgs.size() == 7);  // and the performance profile
  CHECK(md.find("](profile-") != std::string::npos);
  CHECK(count(svgs, "curves-hopper.svg", "curve") == 3);
  CHECK(count(svgs, "curves-hopper.svg", "band") == 3);
  CHECK(count(svgs, "curves-hopper.svg", "legend-line") == 3);
  CHECK(count(svgs, "curves-pendulum.svg", "curve") == 3);
  CHECK(count(svgs, "curves-reach.svg", "curve") == 2);
  CHECK(count(svgs, "curves-reach.svg", "band") == 2);
  CHECK(count(svgs, "curves-flat.svg", "curve") == 2);
  CHECK(count(svgs, "curves-flat.svg", "band") == 0);
  CHECK(count(svgs, "vmf-hopper.svg", "curve") == 2 * 3);
  CHECK(count(svgs, "vmf-hopper.svg", "band") == 2 * 3);
  CHECK(count(svgs, "vmf-pendulum.svg", "curve") == 2 * 3);
  // The mean curve of hopper's baseline has its 7 evaluations: 1 M + 6 L.
  const std::string hopper = slurp(out + "/curves-hopper.svg");
  const auto at = hopper.find("<path class=\"curve\" d=\"");
  REQUIRE(at != std::string::npos);
  const std::string d = hopper.substr(at, hopper.find('"', at + 23) - at);
  CHECK(std::count(d.begin(), d.end(), 'L') == 6);
}

TEST_CASE("bootstrap intervals are reproducible and depend on their runs only",
          "[report]") {
  TempDir tmp;
  make_fixture(tmp.path / "runs");
  auto interval = [&](const std::string &inputs, const std::string &name) {
    const std::string out = tmp / name;
    const Result r = report(inputs + " --out " + sh(out));
    INFO(r.out << r.err);
    REQUIRE(r.code == 0);
    const auto rows = read_report(out + "/report.csv");
    const auto &row = find(rows, "hopper", "vmf-uncertainty");
    return row.at("improvement_lo_pct") + " " + row.at("improvement_hi_pct") +
           " " + row.at("share_better");
  };
  const std::string all = interval(sh(tmp / "runs"), "a");
  CHECK(all == interval(sh(tmp / "runs"), "b"));
  // Only the hopper runs: the same draws, so the same interval.
  CHECK(all == interval(sh((tmp.path / "runs" / "hopper").string()), "c"));
}

TEST_CASE("option last sets how many evaluations make a final performance",
          "[report]") {
  TempDir tmp;
  Spec s;
  s.final = 100;  // evaluations 1e4, 1e4, 98, 99, 100, 101, 102
  make_run(tmp.path / "r", s);
  auto final_mean = [&](const std::string &last) {
    const Result r = report(sh(tmp / "r") + " --last " + last + " --out " +
                            sh(tmp / ("rep" + last)));
    INFO(r.out << r.err);
    REQUIRE(r.code == 0);
    return number(find(read_report(tmp / ("rep" + last) + "/report.csv"),
                       "hopper", "same"),
                  "final_mean");
  };
  CHECK(final_mean("1") == Approx(102));
  CHECK(final_mean("2") == Approx(101.5));  // (101 + 102) / 2
  CHECK(final_mean("5") == Approx(100));
  CHECK(final_mean("6") == Approx((1e4 + 98 + 99 + 100 + 101 + 102) / 6));
  CHECK(final_mean("50") == Approx((2e4 + 500) / 7));  // all seven
  const Result r = report(sh(tmp / "r") + " --last 0 --out " + sh(tmp / "x"));
  CHECK(r.code == 2);
  CHECK(r.err.find("--last") != std::string::npos);
}

TEST_CASE("a list written in its older string form pools without a warning",
          "[report]") {
  TempDir tmp;
  Spec s;
  s.final = 100;
  s.algorithm_extra = "hidden = '64,64'\n";  // before list parameters
  make_run(tmp.path / "a", s);
  s.seed = 1;
  s.algorithm_extra = "hidden = [ 64, 64 ]\n";
  make_run(tmp.path / "b", s);
  const Result same =
      report(sh(tmp / "a") + " " + sh(tmp / "b") + " --out " + sh(tmp / "r1"));
  INFO(same.out << same.err);
  REQUIRE(same.code == 0);
  CHECK(same.out.find("differ in") == std::string::npos);
  s.seed = 2;
  s.algorithm_extra = "hidden = [ 32, 32 ]\n";
  make_run(tmp.path / "c", s);
  const Result other =
      report(sh(tmp / "a") + " " + sh(tmp / "c") + " --out " + sh(tmp / "r2"));
  INFO(other.out << other.err);
  REQUIRE(other.code == 0);
  CHECK(other.out.find("the pooled runs differ in algorithm.hidden") !=
        std::string::npos);
}

TEST_CASE("bad input exits with code 2 and names the problem", "[report]") {
  TempDir tmp;
  fs::create_directories(tmp.path / "empty" / "sub");
  Result r = report(sh(tmp / "empty") + " --out " + sh(tmp / "o"));
  CHECK(r.code == 2);
  CHECK(r.err.find("no run folders") != std::string::npos);

  r = report(sh(tmp / "missing") + " --out " + sh(tmp / "o"));
  CHECK(r.code == 2);
  CHECK(r.err.find("missing: no such folder") != std::string::npos);

  write(tmp.path / "bad" / "config.toml", "[run]\nseed = 0\n[env\n");
  r = report(sh(tmp / "bad") + " --out " + sh(tmp / "o"));
  CHECK(r.code == 2);
  CHECK(r.err.find("bad/config.toml:3:") != std::string::npos);

  write(tmp.path / "noenv" / "config.toml", "[run]\nseed = 0\n");
  r = report(sh(tmp / "noenv") + " --out " + sh(tmp / "o"));
  CHECK(r.code == 2);
  CHECK(r.err.find("noenv/config.toml: [env] has no plugin") !=
        std::string::npos);

  r = run(sh(kExe) + " report");
  CHECK(r.code == 2);
}

TEST_CASE("malformed CSV files are reported with file and line, not fatal",
          "[report]") {
  TempDir tmp;
  const fs::path root = tmp.path / "runs";
  const std::vector<std::pair<std::string, std::string>> broken = {
      {"short-row",
       "step,return_mean,success_rate\n1000,1,\n2000,2\n"},  // line 3: 2 cells
      {"garbage", "step,return_mean\n1000,1\n\x01\xff\xfe,\x80\n"},
      {"no-header", ""},
      {"no-return", "step,return_std\n1000,1\n"},
      {"huge", "step,return_mean\n1000,1e999\n"},
  };
  for (const auto &[name, text] : broken) {
    Spec s;
    s.final = 1;
    make_run(root / name, s);
    write(root / name / "eval.csv", text);
  }
  Spec good;
  good.final = 7;
  make_run(root / "good", good);
  write(root / "good" / "train.csv", "step,x\n1000,1,2\n");  // bad train.csv
  const std::string out = tmp / "rep";
  const Result r = report(sh(root.string()) + " --out " + sh(out));
  INFO(r.out << r.err);
  REQUIRE(r.code == 0);
  CHECK(r.out.find("Runs not included (5)") != std::string::npos);
  CHECK(r.out.find("short-row/eval.csv:3: 2 cells, the header has 3") !=
        std::string::npos);
  CHECK(r.out.find("garbage/eval.csv:3:") != std::string::npos);
  CHECK(r.out.find("no-header/eval.csv:1: no header row") != std::string::npos);
  CHECK(r.out.find("no column 'return_mean'") != std::string::npos);
  CHECK(r.out.find("huge/eval.csv:2:") != std::string::npos);
  // The train.csv problem is a warning: the run's evaluations still count.
  CHECK(r.out.find("good/train.csv:2: 3 cells, the header has 2") !=
        std::string::npos);
  const auto rows = read_report(out + "/report.csv");
  CHECK(number(find(rows, "hopper", "same"), "final_mean") == Approx(7));
  svg_classes(out);  // every figure parses
}

TEST_CASE("the shooting task's action log is drawn with the target",
          "[report]") {
  TempDir tmp;
  const fs::path root = tmp.path / "runs";
  // Training instance 0: 300 steps, warm-up 100 (not drawn); evaluation
  // instance 1: 4 evaluations of 2 episodes each = 4 path points.
  auto log_text = [](double shift) {
    std::ostringstream s;
    s << "instance,step,seed,a0,a1,reward\n";
    for (int i = 1; i <= 300; ++i)
      s << "0," << i << ",123," << 0.001 * i << "," << -0.001 * i + shift
        << ",-1\n";
    for (int e = 0; e < 4; ++e)
      for (int k = 0; k < 2; ++k)
        s << "1," << e * 2 + k + 1 << ",9," << 0.1 * e << "," << -0.1 * e
          << ",-0.5\n";
    return s.str();
  };
  auto make = [&](const std::string &name, const std::string &actor, int seed,
                  const std::string &env_extra) {
    Spec s;
    s.task = "shooting";
    s.actor = actor;
    s.seed = seed;
    s.final = -0.1;
    s.eval_episodes = 2;
    s.warmup_steps = 100;
    s.env_extra = "target_x = 0.25\ntarget_y = -0.5\n" + env_extra;
    make_run(root / name, s);
  };
  make("relative", "same", 0, "action_log = 'my-actions.csv'\n");
  write(root / "relative" / "my-actions.csv", log_text(0));
  make("default-name", "same", 1, "");
  write(root / "default-name" / "actions.csv", log_text(0.1));
  const std::string elsewhere = tmp / "elsewhere.csv";
  write(elsewhere, log_text(0.2));
  make("absolute", "vmf-uncertainty", 0, "action_log = '" + elsewhere + "'\n");
  make("lost", "vmf-uncertainty", 1, "action_log = 'gone.csv'\n");

  const std::string out = tmp / "rep";
  const Result r = report(sh(root.string()) + " --out " + sh(out));
  INFO(r.out << r.err);
  REQUIRE(r.code == 0);
  CHECK(r.out.find("action log 'gone.csv'") != std::string::npos);
  const auto svgs = svg_classes(out);
  CHECK(count(svgs, "actions-shooting.svg", "action-path") == 3);
  CHECK(count(svgs, "actions-shooting.svg", "eval-action") == 3 * 4);
  CHECK(count(svgs, "actions-shooting.svg", "path-start") == 3);
  CHECK(count(svgs, "actions-shooting.svg", "path-end") == 3);
  CHECK(count(svgs, "actions-shooting.svg", "train-action") == 3 * 200);
  CHECK(count(svgs, "actions-shooting.svg", "target") == 1);
  CHECK(count(svgs, "actions-shooting.svg", "legend-line") == 2);
  const std::string svg = slurp(out + "/actions-shooting.svg");
  CHECK(svg.find("a* = (0.25, -0.5)") != std::string::npos);
}

TEST_CASE("names are escaped in every figure and a vMF critic sampler is found",
          "[report]") {
  TempDir tmp;
  Spec s;
  s.task = "t&<x>\"'";
  s.algorithm = "alg|\u03ba";
  s.critic = "vmf-rank";
  s.vmf_columns = true;
  s.vmf_part = "critic_sampler";
  s.final = 3;
  make_run(tmp.path / "runs" / "a", s);
  s.seed = 1;
  make_run(tmp.path / "runs" / "b", s);
  s.seed = 2;  // a broken train.csv: out of the diagnostics, still pooled
  make_run(tmp.path / "runs" / "c", s);
  write(tmp.path / "runs" / "c" / "train.csv", "step,x\n1000\n");
  const std::string out = tmp / "rep";
  const Result r = report(sh(tmp / "runs") + " --out " + sh(out));
  INFO(r.out << r.err);
  REQUIRE(r.code == 0);
  const auto svgs = svg_classes(out);
  REQUIRE(svgs.size() == 2);
  CHECK(count(svgs, "curves-t__x___.svg", "curve") == 1);
  CHECK(count(svgs, "vmf-t__x___.svg", "curve") == 3);
  CHECK(count(svgs, "vmf-t__x___.svg", "band") == 3);
  CHECK(slurp(out + "/vmf-t__x___.svg")
            .find("vmf-rank / same: critic_sampler (2 of 3 seeds)") !=
        std::string::npos);
  CHECK(r.out.find("c/train.csv:2: 1 cell, the header has 2") !=
        std::string::npos);
  CHECK(find(read_report(out + "/report.csv"), "t&<x>\"'", "same", "vmf-rank")
            .at("seeds") == "3");
  // A markdown table cell keeps its '|' escaped.
  CHECK(slurp(out + "/report.md").find("alg\\|\u03ba") != std::string::npos);

  // The escaping itself: markup, control characters, broken UTF-8.
  namespace svg = vmfer::host::svg;
  CHECK(svg::escape("a<b>&\"'") == "a&lt;b&gt;&amp;&quot;&apos;");
  CHECK(svg::escape("x\x01y\x7f") == "x?y?");
  CHECK(svg::escape("\xff\xc3(\xe2\x82") ==
        "?"
        "?(?"
        "?");
  CHECK(svg::escape("\xed\xa0\x80") == "???");  // a UTF-16 surrogate
  CHECK(svg::escape("\u03ba\u00e9") == "\u03ba\u00e9");
  // Tick labels: decimals as the step needs, k and M for large values.
  using Labels = std::vector<std::string>;
  CHECK(svg::tick_labels(svg::ticks(0, 1e6)) ==
        Labels{"0", "0.2M", "0.4M", "0.6M", "0.8M", "1.0M"});
  CHECK(svg::tick_labels(svg::ticks(0, 20000)) ==
        Labels{"0", "5k", "10k", "15k", "20k"});
  CHECK(svg::tick_labels(svg::ticks(-1500, -1400)) ==
        Labels{"-1500", "-1480", "-1460", "-1440", "-1420", "-1400"});
  CHECK(svg::tick_labels(svg::ticks(0, 1)) ==
        Labels{"0", "0.2", "0.4", "0.6", "0.8", "1.0"});
  write(tmp.path / "x" / "t.svg",
        svg::line_chart(std::string("\x01<&\xff\xfe") + "\u03ba", "n\xc0", {},
                        {{"\x80", "#000", false}}));
  CHECK(svg_classes(tmp / "x").size() == 1);
}
