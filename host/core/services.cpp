// The host services of an instance (instances.hpp): metrics averaged per
// logging interval, the run's log, and the vmfer_host_t that reports to them
// for one part.
#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>

#include "core/errors.hpp"
#include "core/guard.hpp"
#include "core/instances.hpp"

namespace vmfer::host {

// --- metrics and log --------------------------------------------------------

std::size_t Metrics::slot(const std::string &name) {
  auto it = index_.find(name);
  if (it != index_.end()) return it->second;
  slots_.push_back({name, 0.0, 0});
  index_.emplace(name, slots_.size() - 1);
  return slots_.size() - 1;
}

void Metrics::add(std::size_t slot, double value) {
  if (!std::isfinite(value)) {
    ++dropped_;
    return;
  }
  slots_[slot].sum += value;
  slots_[slot].count += 1;
}

std::vector<std::pair<std::string, double>> Metrics::flush() {
  std::vector<std::pair<std::string, double>> out;
  for (auto &acc : slots_) {
    if (acc.count) out.emplace_back(acc.name, acc.sum / double(acc.count));
    acc.sum = 0.0;
    acc.count = 0;
  }
  return out;
}

void Metrics::restore(const std::vector<Accumulator> &slots, uint64_t dropped) {
  for (const auto &a : slots) {
    const std::size_t i = slot(a.name);
    slots_[i].sum = a.sum;
    slots_[i].count = a.count;
  }
  dropped_ = dropped;
}

void Services::report(const char *name, std::size_t n, double value) {
  for (const auto &[known, slot] : known_)
    if (known.size() == n && std::memcmp(known.data(), name, n) == 0)
      return metrics.add(slot, value);
  const std::string local(name, n);
  known_.emplace_back(local, metrics.slot(part_ + "/" + local));
  metrics.add(known_.back().second, value);
}

Log::~Log() {
  if (file_) {
    set_fault_log_fd(-1);
    std::fclose(file_);
  }
}

void Log::open(const std::string &path) {
  // Appended to, never followed: a log.txt that is a link (to a file outside
  // the run folder) is refused, like every other run file.
  const int fd =
      ::open(path.c_str(),
             O_WRONLY | O_CREAT | O_APPEND | O_NOFOLLOW | O_CLOEXEC, 0644);
  if (fd < 0 && errno == ELOOP)
    throw RunError(path +
                   ": is a symbolic link; the log of a run is a file of its "
                   "own (move the link away)");
  if (fd >= 0) file_ = ::fdopen(fd, "a");
  if (!file_) {
    const int err = errno;
    if (fd >= 0) ::close(fd);
    throw RunError(path +
                   ": cannot open the log for writing: " + std::strerror(err));
  }
  set_fault_log_fd(fileno(file_));
  for (const auto &line : pending_) std::fprintf(file_, "%s\n", line.c_str());
  pending_.clear();
  std::fflush(file_);
}

void Log::to_file(const std::string &line) {
  if (!file_) {
    pending_.push_back(line);
    return;
  }
  std::fprintf(file_, "%s\n", line.c_str());
  std::fflush(file_);
}

void Log::write(int32_t level, const std::string &part,
                const std::string &msg) {
  static const char *const names[] = {"debug", "info", "warning", "error"};
  const char *lv = (level >= 0 && level <= 3) ? names[level] : "info";
  const std::string line =
      (part.empty() ? std::string() : "[" + part + "] ") + lv + ": " + msg;
  to_file(line);
  if (level >= min_stderr_level) {
    if (before_stderr) before_stderr();
    std::fprintf(stderr, "%s\n", line.c_str());
  }
}

void Log::write_file(int32_t level, const std::string &msg) {
  static const char *const names[] = {"debug", "info", "warning", "error"};
  to_file(std::string((level >= 0 && level <= 3) ? names[level] : "info") +
          ": " + msg);
}

namespace {

void host_log(const vmfer_host_t *h, int32_t level, const char *msg) {
  auto *s = static_cast<Services *>(h->host_data);
  s->log.write(level, s->part(),
               msg ? std::string(msg, strnlen(msg, 4096)) : "");
}

void host_metric(const vmfer_host_t *h, const char *name, double value) {
  auto *s = static_cast<Services *>(h->host_data);
  if (!name) return;
  const std::size_t n = strnlen(name, VMFER_METRIC_NAME_SIZE);
  if (n == 0 || n >= VMFER_METRIC_NAME_SIZE) return;
  s->report(name, n, value);
}

const void *host_extension(const vmfer_host_t *, const char *) {
  return nullptr;
}

}  // namespace

Services::Services(std::string part, Metrics &m, Log &l)
    : metrics(m),
      log(l),
      part_(std::move(part)),
      c_{VMFER_ABI_VERSION_INIT, this, &host_log, &host_metric,
         &host_extension} {}

}  // namespace vmfer::host
