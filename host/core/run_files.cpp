#include "core/run_files.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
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

/// The pid a lock file holds (0: none, or not a pid).
long read_pid(int fd) {
  char buf[32] = {};
  if (::pread(fd, buf, sizeof buf - 1, 0) <= 0) return 0;
  const long pid = std::strtol(buf, nullptr, 10);
  return pid > 0 ? pid : 0;
}

/// Opens and locks path; -1 with errno EWOULDBLOCK (and *holder set) when
/// another process holds it.
int take_lock(const std::string &path, long *holder) {
  for (int attempt = 0; attempt < 100; ++attempt) {
    const int fd =
        ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC | O_NOFOLLOW, 0644);
    if (fd < 0) return -1;
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
      const int err = errno;
      // The holder writes its pid just after it takes the lock.
      for (int i = 0; i < 50 && !(*holder = read_pid(fd)); ++i) ::usleep(2000);
      ::close(fd);
      errno = err;
      return -1;
    }
    // The owner removes the file before it lets go: a lock on a removed
    // file owns nothing, so take the one now at the path.
    struct stat held {
    }, now{};
    if (::fstat(fd, &held) == 0 && ::stat(path.c_str(), &now) == 0 &&
        held.st_dev == now.st_dev && held.st_ino == now.st_ino)
      return fd;
    ::close(fd);
  }
  errno = EAGAIN;
  return -1;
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

RunLock::RunLock(const std::string &run_dir, bool writable_only)
    : path_((fs::path(run_dir) / kLockFile).string()) {
  long holder = 0;
  fd_ = take_lock(path_, &holder);
  if (fd_ < 0 && writable_only && (errno == EACCES || errno == EROFS)) return;
  if (fd_ < 0 && errno == EWOULDBLOCK)
    throw RunError("run folder " + run_dir + " is in use by process " +
                   (holder ? std::to_string(holder) : "(pid unknown)") +
                   " (it holds " + path_ +
                   "); one process at a time may write a run folder");
  if (fd_ < 0)
    throw RunError(path_ +
                   ": cannot lock the run folder: " + std::strerror(errno));
  const long was = read_pid(fd_);
  if (was && was != long(::getpid())) stale_pid_ = was;
  const std::string text = std::to_string(::getpid()) + "\n";
  if (::ftruncate(fd_, 0) != 0 ||
      ::pwrite(fd_, text.data(), text.size(), 0) != ssize_t(text.size())) {
    const std::string why = std::strerror(errno);
    ::close(fd_);
    throw RunError(path_ + ": cannot write: " + why);
  }
  // Checkpoint temporaries are their writer's alone; any found now belong
  // to a writer that has died.
  const std::string tmp = std::string(kCheckpointFile) + ".tmp";
  std::error_code ec;
  for (const auto &e : fs::directory_iterator(run_dir, ec)) {
    const std::string name = e.path().filename().string();
    if (name.compare(0, tmp.size(), tmp) == 0) fs::remove(e.path(), ec);
  }
}

RunLock::~RunLock() {
  if (fd_ < 0) return;
  // Removed while still held, so that no one takes a lock on a file that
  // is no longer the folder's (take_lock checks).
  ::unlink(path_.c_str());
  ::close(fd_);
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
