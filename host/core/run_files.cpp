#include "core/run_files.hpp"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/errors.hpp"
#include "core/loader.hpp"

namespace fs = std::filesystem;

namespace vmfer::host {

namespace {

/// Writes text to path through a temporary file and a rename.
void write_atomically(const std::string &path, const std::string &text) {
  const std::string tmp = path + ".tmp";
  std::FILE *f = std::fopen(tmp.c_str(), "w");
  if (!f) throw RunError(tmp + ": cannot write: " + std::strerror(errno));
  const bool ok = std::fwrite(text.data(), 1, text.size(), f) == text.size();
  const int err = errno;
  if (std::fclose(f) != 0 || !ok) {
    std::remove(tmp.c_str());
    throw RunError(tmp + ": cannot write: " + std::strerror(ok ? errno : err));
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0)
    throw RunError(path + ": cannot replace: " + std::strerror(errno));
}

std::string toml_string(const std::string &s) {
  std::ostringstream o;
  o << toml::value<std::string>(s);
  return o.str();
}

}  // namespace

std::string format_number(const char *format, double x) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, x);
  return buf;
}

CsvTable::CsvTable(std::string path, std::vector<std::string> fixed)
    : path_(std::move(path)), columns_(std::move(fixed)) {
  if (!columns_.empty()) rewrite();
}

std::string CsvTable::line(const std::vector<std::string> &cells) const {
  std::string out;
  for (std::size_t c = 0; c < columns_.size(); ++c) {
    if (c) out += ',';
    if (c < cells.size()) out += cells[c];
  }
  return out + "\n";
}

void CsvTable::add(
    const std::vector<std::pair<std::string, std::string>> &row) {
  bool grew = false;
  std::vector<std::string> cells(columns_.size());
  for (const auto &[k, v] : row) {
    auto it = std::find(columns_.begin(), columns_.end(), k);
    if (it == columns_.end()) {
      columns_.push_back(k);
      cells.emplace_back();
      it = columns_.end() - 1;
      grew = true;
    }
    cells[std::size_t(it - columns_.begin())] = v;
  }
  rows_.push_back(std::move(cells));
  if (grew || rows_.size() == 1)
    rewrite();
  else
    append(rows_.back());
}

void CsvTable::rewrite() const {
  std::string text;
  for (std::size_t c = 0; c < columns_.size(); ++c)
    text += (c ? "," : "") + columns_[c];
  text += "\n";
  for (const auto &r : rows_) text += line(r);
  write_atomically(path_, text);
}

void CsvTable::append(const std::vector<std::string> &cells) const {
  std::FILE *f = std::fopen(path_.c_str(), "a");
  if (!f) throw RunError(path_ + ": cannot write: " + std::strerror(errno));
  const std::string l = line(cells);
  const bool ok = std::fwrite(l.data(), 1, l.size(), f) == l.size();
  if (std::fclose(f) != 0 || !ok)
    throw RunError(path_ + ": cannot write: " + std::strerror(errno));
}

void CsvTable::save(StateOut &out) const {
  out.put<uint64_t>(columns_.size());
  for (const auto &c : columns_) out.put_string(c);
  out.put<uint64_t>(rows_.size());
  for (const auto &r : rows_) {
    out.put<uint64_t>(r.size());
    for (const auto &cell : r) out.put_string(cell);
  }
}

void CsvTable::load(StateIn &in) {
  columns_.assign(in.get<uint64_t>(), {});
  for (auto &c : columns_) c = in.get_string();
  rows_.assign(in.get<uint64_t>(), {});
  for (auto &r : rows_) {
    r.assign(in.get<uint64_t>(), {});
    for (auto &cell : r) cell = in.get_string();
  }
  if (!columns_.empty()) rewrite();
}

void write_status(const std::string &run_dir, const std::string &state,
                  uint64_t step, uint64_t steps, const std::string &message) {
  std::string text = "# The state of this run, rewritten as it changes.\n";
  text += "state = " + toml_string(state) + "\n";
  text += "step = " + std::to_string(step) + "\n";
  text += "steps = " + std::to_string(steps) + "\n";
  if (!message.empty()) text += "message = " + toml_string(message) + "\n";
  write_atomically((fs::path(run_dir) / kStatusFile).string(), text);
}

std::string config_text(const Config &cfg) {
  std::ostringstream f;
  f << "# Resolved configuration of this run (every default filled in).\n"
    << "# Source: " << cfg.source << "\n"
    << "# Plugins:\n";
  for (const Part *p :
       {&cfg.env, &cfg.algorithm, &cfg.critic_sampler, &cfg.actor_sampler})
    if (p->plugin)
      f << "#   " << p->section << " = " << p->plugin_id << " "
        << p->plugin->desc->version << " (" << p->plugin->library->path
        << ")\n";
  // The table repeats the run: run.out is left to the next run (a new
  // folder), and plugin_paths names the folder of every plugin the run used
  // that is not built in (found through VMFER_PLUGIN_PATH, say).
  toml::table t = cfg.to_toml();
  if (toml::table *run = t["run"].as_table()) run->insert_or_assign("out", "");
  toml::array *paths = t["plugin_paths"].as_array();
  const std::string builtin =
      fs::weakly_canonical(PluginSet::builtin_dir()).string();
  for (const Part *p :
       {&cfg.env, &cfg.algorithm, &cfg.critic_sampler, &cfg.actor_sampler}) {
    if (!p->plugin || !paths) continue;
    const std::string dir =
        fs::weakly_canonical(
            fs::absolute(p->plugin->library->path).parent_path())
            .string();
    if (dir == builtin) continue;
    bool listed = false;
    for (const auto &e : *paths)
      if (const auto *v = e.as_string())
        listed =
            listed || v->get() == dir || v->get() == p->plugin->library->path;
    if (!listed) paths->push_back(dir);
  }
  f << "\n"
    << toml::toml_formatter(t, toml::toml_formatter::default_flags |
                                   toml::format_flags::relaxed_float_precision)
    << "\n";
  return f.str();
}

}  // namespace vmfer::host
