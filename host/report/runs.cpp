#include "report/runs.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include <toml++/toml.h>

#include "core/errors.hpp"

namespace vmfer::host::report {

namespace fs = std::filesystem;

namespace {

bool is_file(const fs::path &p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec);
}

void flatten(const toml::table &t, const std::string &prefix,
             std::map<std::string, std::string> &out) {
  for (const auto &[key, node] : t) {
    const std::string name = prefix + std::string(key.str());
    if (const toml::table *sub = node.as_table()) {
      flatten(*sub, name + ".", out);
    } else if (const auto *s = node.as_string()) {
      out[name] = s->get();
    } else if (const toml::array *a = node.as_array();
               a && !a->empty() && a->is_homogeneous<int64_t>()) {
      // A list of integers reads as its older string form ("256,256"), so
      // runs written before list parameters pool with today's.
      std::string text;
      for (const auto &e : *a)
        text += (text.empty() ? "" : ",") + std::to_string(*e.value<int64_t>());
      out[name] = text;
    } else {
      std::ostringstream os;
      node.visit([&](const auto &v) { os << v; });
      out[name] = os.str();
    }
  }
}

std::string toml_error(const std::string &file, const toml::parse_error &e) {
  return file + ":" + std::to_string(e.source().begin.line) + ":" +
         std::to_string(e.source().begin.column) + ": " +
         std::string(e.description());
}

}  // namespace

// --- finding run folders
// ------------------------------------------------------

std::vector<std::string> find_run_folders(
    const std::vector<std::string> &inputs) {
  std::vector<std::string> found;
  std::set<std::string> seen;  // canonical paths
  auto add = [&](const fs::path &dir) {
    std::error_code ec;
    fs::path key = fs::weakly_canonical(dir, ec);
    if (ec) key = fs::absolute(dir, ec);
    if (seen.insert(key.string()).second)
      found.push_back(dir.lexically_normal().string());
  };
  for (const std::string &input : inputs) {
    std::error_code ec;
    fs::path root(input);
    if (!fs::exists(root, ec)) throw ConfigError(input + ": no such folder");
    // A run's config.toml stands for its folder (e.g. runs/*/config.toml).
    if (root.filename() == "config.toml" && is_file(root))
      root = root.has_parent_path() ? root.parent_path() : fs::path(".");
    if (!fs::is_directory(root, ec))
      throw ConfigError(input +
                        ": not a folder (give run folders, or folders that "
                        "hold run folders)");
    if (is_file(root / "config.toml")) {
      add(root);
      continue;
    }
    std::vector<fs::path> here;
    fs::recursive_directory_iterator it(
        root, fs::directory_options::skip_permission_denied, ec);
    if (ec)
      throw ConfigError(input + ": cannot read the folder: " + ec.message());
    for (const fs::recursive_directory_iterator end; it != end;
         it.increment(ec)) {
      if (ec) break;
      std::error_code e2;
      if (!it->is_directory(e2)) continue;
      if (is_file(it->path() / "config.toml")) {
        here.push_back(it->path());
        it.disable_recursion_pending();
      }
    }
    if (ec)
      throw ConfigError(input + ": cannot read the folder: " + ec.message());
    std::sort(here.begin(), here.end());
    for (const auto &p : here) add(p);
  }
  if (found.empty()) {
    std::string list;
    for (std::size_t i = 0; i < inputs.size(); ++i)
      list += (i ? ", " : "") + inputs[i];
    throw ConfigError("no run folders (folders with a config.toml) in " + list);
  }
  std::sort(found.begin(), found.end());
  return found;
}

// --- one run
// ------------------------------------------------------------------

const char *state_name(State s) {
  switch (s) {
    case State::Finished:
      return "finished";
    case State::Running:
      return "running";
    case State::Interrupted:
      return "interrupted";
    case State::Failed:
      return "failed";
    case State::Unfinished:
      return "unfinished";
    case State::Unreadable:
      return "unreadable";
    case State::NoEvaluations:
      return "no evaluations";
    case State::Disordered:
      return "steps out of order";
  }
  return "?";
}

double Run::setting_real(const std::string &key, double fallback) const {
  const auto it = settings.find(key);
  if (it == settings.end()) return fallback;
  double v = NAN;
  return !*parse_number(it->second, v) && std::isfinite(v) ? v : fallback;
}

std::string Run::setting_text(const std::string &key) const {
  const auto it = settings.find(key);
  return it == settings.end() ? std::string() : it->second;
}

namespace {

/// After the first step out of order: what it usually means.
const char *const kTwoWriters =
    "; two processes wrote this run folder at once?";

void read_state(Run &run) {
  const fs::path dir(run.dir);
  const fs::path status = dir / "status.toml";
  if (is_file(status)) {
    toml::table t;
    try {
      t = toml::parse_file(status.string());
    } catch (const toml::parse_error &e) {
      run.state = State::Unreadable;
      run.detail = toml_error(status.string(), e);
      return;
    }
    const auto state = t["state"].value<std::string>();
    const auto step = t["step"].value<int64_t>();
    const auto steps = t["steps"].value<int64_t>();
    std::string at;
    if (step)
      at = "at step " + std::to_string(*step) +
           (steps ? "/" + std::to_string(*steps) : std::string());
    if (!state) {
      run.state = State::Unreadable;
      run.detail = status.string() + ": no state";
    } else if (*state == "finished") {
      run.state = State::Finished;
    } else if (*state == "running") {
      run.state = State::Running;
      run.detail = "running or killed" + (at.empty() ? "" : ", " + at);
    } else if (*state == "interrupted") {
      run.state = State::Interrupted;
      run.detail = at;
    } else if (*state == "failed") {
      run.state = State::Failed;
      run.detail = at;
      if (auto m = t["message"].value<std::string>())
        run.detail += (at.empty() ? "" : ": ") + *m;
    } else {
      run.state = State::Unreadable;
      run.detail = status.string() + ": unknown state '" + clip(*state) + "'";
    }
    return;
  }
  // Older runs: log.txt tells.
  std::ifstream log(dir / "log.txt");
  if (!log) {
    run.state = State::Unfinished;
    run.detail = "no status.toml and no log.txt";
    return;
  }
  std::string line;
  while (std::getline(log, line))
    if (line.find("finished after") != std::string::npos) {
      run.state = State::Finished;
      return;
    }
  run.state = State::Unfinished;
  run.detail = "no status.toml, and log.txt has no 'finished after' line";
}

void read_eval(Run &run, std::size_t keep) {
  const std::string path = (fs::path(run.dir) / "eval.csv").string();
  if (!is_file(path)) {
    run.state = State::Unreadable;
    run.detail = path + ": missing";
    return;
  }
  try {
    CsvReader reader(path);
    for (const char *need : {"step", "return_mean"})
      if (reader.column(need) < 0) {
        run.state = State::Unreadable;
        run.detail = path + ": no column '" + need + "'";
        return;
      }
    run.eval = summarise_csv(reader, keep);
  } catch (const CsvError &e) {
    run.state = State::Unreadable;
    run.detail = e.what();
    return;
  }
  if (run.eval.rows == 0) {
    run.state = State::NoEvaluations;
    run.detail = path + " has no rows";
    return;
  }
  if (!run.eval.disorder.empty()) {
    run.state = State::Disordered;
    run.detail = run.eval.disorder + kTwoWriters;
    return;
  }
  // A goal task's runs have a success rate in some row.
  const int c = run.eval.column("success_rate");
  run.goal =
      c >= 0 && run.eval.non_finite[std::size_t(c)].count < run.eval.rows;
}

void read_train(Run &run) {
  const std::string path = (fs::path(run.dir) / "train.csv").string();
  if (!is_file(path)) {
    run.train_problem = path + ": missing";
    return;
  }
  try {
    CsvReader reader(path);
    if (reader.column("step") < 0) {
      run.train_problem = path + ": no column 'step'";
      return;
    }
    run.train = summarise_csv(reader, 1);
  } catch (const CsvError &e) {
    run.train_problem = e.what();
    return;
  }
  if (!run.train.disorder.empty()) {
    run.state = State::Disordered;
    run.detail = run.train.disorder + kTwoWriters;
  }
}

}  // namespace

Run read_run(const std::string &dir, std::size_t keep) {
  Run run;
  run.dir = dir;
  const std::string file = (fs::path(dir) / "config.toml").string();
  toml::table config;
  try {
    config = toml::parse_file(file);
  } catch (const toml::parse_error &e) {
    throw ConfigError(toml_error(file, e) + " (unreadable config.toml)");
  } catch (const std::exception &e) {
    throw ConfigError(file + ": cannot read: " + e.what());
  }
  flatten(config, "", run.settings);
  auto plugin = [&](const char *table, const char *fallback) {
    const auto v = config[table]["plugin"].value<std::string>();
    if (v && !v->empty()) return *v;
    if (fallback) return std::string(fallback);
    throw ConfigError(file + ": [" + table +
                      "] has no plugin = \"<id>\" (not a vmfer run folder?)");
  };
  run.task = plugin("env", nullptr);
  run.algorithm = plugin("algorithm", nullptr);
  run.critic = plugin("critic_sampler", "uniform");
  run.actor = plugin("actor_sampler", "same");
  if (const toml::node *seed = config["run"]["seed"].node()) {
    const auto v = seed->value<int64_t>();
    if (!v) throw ConfigError(file + ": [run] seed is not an integer");
    run.seed = *v;
  }
  read_state(run);
  if (run.state == State::Finished) read_eval(run, keep);
  if (run.state == State::Finished) read_train(run);
  return run;
}

// --- shooting action log
// ------------------------------------------------------

std::string find_action_log(const Run &run, std::string &configured) {
  configured.clear();
  const std::string name = run.setting_text("env.action_log");
  if (!name.empty()) {
    const fs::path p(name);
    if (p.is_absolute()) {
      if (is_file(p)) return p.string();
    } else {
      if (is_file(fs::path(run.dir) / p))
        return (fs::path(run.dir) / p).string();
      if (is_file(p)) return p.string();
    }
    // A run folder copied elsewhere (results/): the log under its own name.
    const fs::path here = fs::path(run.dir) / p.filename();
    if (!p.filename().empty() && is_file(here)) return here.string();
    configured = name;
  }
  const fs::path fallback = fs::path(run.dir) / "actions.csv";
  if (is_file(fallback)) return fallback.string();
  return "";
}

ActionLog read_action_log(const std::string &path) {
  CsvReader csv(path);
  const int ci = csv.column("instance"), cs = csv.column("step"),
            c0 = csv.column("a0"), c1 = csv.column("a1");
  for (auto [c, name] :
       {std::pair<int, const char *>{ci, "instance"}, {c0, "a0"}, {c1, "a1"}})
    if (c < 0) throw CsvError(path + ":1: no column '" + name + "'");
  ActionLog log;
  log.path = path;
  while (csv.next()) {
    const auto &r = csv.row();
    if (std::isnan(r[std::size_t(ci)]))
      throw CsvError(path + ":" + std::to_string(csv.line()) +
                     ": empty instance");
    log.rows.push_back(
        {r[std::size_t(ci)],
         cs >= 0 ? r[std::size_t(cs)] : double(log.rows.size() + 1),
         r[std::size_t(c0)], r[std::size_t(c1)]});
  }
  return log;
}

}  // namespace vmfer::host::report
