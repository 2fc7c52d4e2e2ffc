// A run folder as the sweep finds it before it starts: finished, to resume
// from its checkpoint, or to move aside and start afresh; and whether it
// holds a run of the same configuration.
#include "sweep/run_folder.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "core/errors.hpp"
#include "sweep/file.hpp"

namespace fs = std::filesystem;

namespace vmfer::host::sweep {

namespace {

bool is_number(const toml::node &n) {
  return n.is_integer() || n.is_floating_point();
}

bool same_value(const toml::node &a, const toml::node &b) {
  if (is_number(a) && is_number(b)) {
    const double x = *a.value<double>(), y = *b.value<double>();
    return x == y ||
           std::fabs(x - y) <= 1e-5 * std::max(std::fabs(x), std::fabs(y));
  }
  if (a.type() != b.type()) return false;
  if (const auto *aa = a.as_array()) {
    const auto *bb = b.as_array();
    if (aa->size() != bb->size()) return false;
    for (std::size_t i = 0; i < aa->size(); ++i)
      if (!same_value(*aa->get(i), *bb->get(i))) return false;
    return true;
  }
  return plain_text(a) == plain_text(b);
}

void differences(const toml::table &expected, const toml::table &found,
                 const std::string &table, std::string &out) {
  for (const auto &[k, v] : expected) {
    if (!out.empty()) return;
    const std::string key(k.str());
    if (table.empty() && key == "plugin_paths") continue;
    const toml::node *f = found.get(key);
    if (!f) continue;  // written by another version of vmfer
    if (v.is_table() && f->is_table()) {
      differences(*v.as_table(), *f->as_table(), key, out);
      continue;
    }
    if (!same_value(v, *f))
      out = (table.empty() ? "" : "[" + table + "] ") + key + ": " +
            plain_text(v) + " in the sweep, " + plain_text(*f) +
            " in the folder";
  }
}

/// Run folders written before status.toml existed: finished when log.txt
/// says so (the rule of `vmfer report`).
bool finished_without_status(const fs::path &dir) {
  std::ifstream f(dir / "log.txt");
  std::string line;
  while (std::getline(f, line))
    if (line.find("finished after") != std::string::npos) return true;
  return false;
}

}  // namespace

std::optional<Status> read_status(const std::string &run_dir) {
  const fs::path p = fs::path(run_dir) / "status.toml";
  std::error_code ec;
  if (!fs::is_regular_file(p, ec)) return std::nullopt;
  try {
    const toml::table t = toml::parse_file(p.string());
    Status s;
    s.state = t["state"].value_or(std::string());
    s.step = t["step"].value_or(int64_t(0));
    s.steps = t["steps"].value_or(int64_t(0));
    s.message = t["message"].value_or(std::string());
    return s;
  } catch (const toml::parse_error &) {
    return std::nullopt;
  }
}

std::string config_difference(const toml::table &expected,
                              const toml::table &found) {
  std::string out;
  differences(expected, found, "", out);
  return out;
}

PriorState classify(const std::string &run_dir, const toml::table &expected,
                    const Normalizer &normalize) {
  const fs::path dir(run_dir);
  std::error_code ec;
  PriorState p;
  if (!fs::exists(dir, ec)) return p;
  if (!fs::is_directory(dir, ec))
    throw ConfigError(run_dir + " exists and is not a folder");
  if (fs::is_empty(dir, ec)) return p;

  const fs::path config = dir / "config.toml";
  bool config_ok = false;
  if (fs::is_regular_file(config, ec)) {
    try {
      const toml::table found = toml::parse_file(config.string());
      std::string diff = config_difference(expected, found);
      if (!diff.empty() && normalize) {
        if (const std::optional<toml::table> again = normalize(config.string()))
          if (config_difference(expected, *again).empty()) diff.clear();
      }
      if (!diff.empty())
        throw ConfigError(run_dir + " holds a run of another configuration (" +
                          diff +
                          "); choose another --out, or move the folder away");
      config_ok = true;
    } catch (const toml::parse_error &) {
    }
  }
  const std::optional<Status> status = read_status(run_dir);
  const bool finished = config_ok && (status ? status->state == "finished"
                                             : finished_without_status(dir));
  if (finished) {
    p.kind = Prior::Finished;
    return p;
  }
  if (config_ok && fs::is_regular_file(dir / "checkpoint.vmfer", ec)) {
    p.kind = Prior::Resume;
    p.step = status ? status->step : 0;
    p.note = status ? status->state : "no status.toml";
    return p;
  }
  p.kind = Prior::Restart;
  p.note = !config_ok ? "no config.toml"
           : status   ? "state " + status->state + ", no checkpoint"
                      : "no checkpoint";
  return p;
}

std::string move_aside(const std::string &run_dir) {
  for (int n = 1;; ++n) {
    const std::string to = run_dir + ".failed-" + std::to_string(n);
    std::error_code ec;
    if (fs::exists(to, ec)) continue;
    fs::rename(run_dir, to, ec);
    if (ec)
      throw RunError("cannot move " + run_dir + " to " + to + ": " +
                     ec.message());
    return to;
  }
}

}  // namespace vmfer::host::sweep
