#include "core/checkpoint.hpp"

#include <fcntl.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>

#include "core/errors.hpp"
#include "core/seeds.hpp"
#include "core/streams.hpp"

namespace fs = std::filesystem;

namespace vmfer::host {

namespace {

constexpr char kMagic[8] = {'V', 'M', 'F', 'E', 'R', 'C', 'K', 'P'};
constexpr uint32_t kHeaderSize = 32;
constexpr uint32_t kMaxName = 256;

struct Header {
  char magic[8];
  uint32_t format;
  uint32_t header_size;
  uint64_t body_size;
  uint32_t body_crc;
  uint32_t header_crc;
};
static_assert(sizeof(Header) == kHeaderSize, "checkpoint header layout");

uint32_t crc(uint32_t c, const void *p, uint64_t n) {
  const auto *b = static_cast<const Bytef *>(p);
  while (n) {
    const uInt k = uInt(std::min<uint64_t>(n, 1u << 30));
    c = uint32_t(crc32(c, b, k));
    b += k;
    n -= k;
  }
  return c;
}

std::string sys_error() { return std::strerror(errno); }

}  // namespace

// --- StateOut / StateIn
// -------------------------------------------------------

void StateOut::raw(const void *p, std::size_t n) {
  const auto *b = static_cast<const uint8_t *>(p);
  bytes_.insert(bytes_.end(), b, b + n);
}

void StateOut::put_string(const std::string &s) {
  put<uint64_t>(s.size());
  raw(s.data(), s.size());
}

void StateIn::raw(void *p, std::size_t n) {
  if (n > std::size_t(end_ - p_)) short_read();
  if (n) std::memcpy(p, p_, n);
  p_ += n;
}

std::string StateIn::get_string() {
  const uint64_t n = get<uint64_t>();
  if (n > uint64_t(end_ - p_)) short_read();
  std::string s(reinterpret_cast<const char *>(p_), n);
  p_ += n;
  return s;
}

void StateIn::finish() const {
  if (p_ != end_)
    throw RunError("checkpoint section '" + what_ + "' has " +
                   std::to_string(end_ - p_) + " unexpected trailing bytes");
}

void StateIn::short_read() const {
  throw RunError("checkpoint section '" + what_ +
                 "' is shorter than its "
                 "contents say (a damaged or foreign checkpoint)");
}

// --- writer
// -------------------------------------------------------------------

namespace {

/// checkpoint.vmfer.tmp.PID.N: a temporary of this writer alone, so that
/// two writers never write or rename each other's file.
std::string temporary_name(const std::string &run_dir) {
  static std::atomic<uint64_t> count{0};
  return (fs::path(run_dir) / kCheckpointFile).string() + ".tmp." +
         std::to_string(::getpid()) + "." + std::to_string(count++);
}

}  // namespace

CheckpointWriter::CheckpointWriter(const std::string &run_dir)
    : tmp_(temporary_name(run_dir)),
      final_((fs::path(run_dir) / kCheckpointFile).string()),
      dir_(run_dir) {
  // Made new (O_EXCL, never through a link): a file already at the name is
  // a dead writer's leftover (the same pid and count), removed first.
  int fd = -1;
  for (int i = 0; i < 2 && fd < 0; ++i) {
    fd = ::open(tmp_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
    if (fd < 0 && errno == EEXIST && i == 0) std::remove(tmp_.c_str());
  }
  if (fd >= 0) f_ = ::fdopen(fd, "wb");
  if (!f_) {
    const std::string why = sys_error();
    if (fd >= 0) {
      ::close(fd);
      std::remove(tmp_.c_str());
    }
    throw RunError(tmp_ + ": cannot write the checkpoint: " + why);
  }
  const Header placeholder{};
  if (std::fwrite(&placeholder, sizeof placeholder, 1, f_) != 1)
    throw RunError(tmp_ + ": cannot write the checkpoint: " + sys_error());
}

CheckpointWriter::~CheckpointWriter() {
  if (f_) {
    std::fclose(f_);
    std::remove(tmp_.c_str());
  }
}

void CheckpointWriter::put(const void *data, uint64_t size) {
  if (size && std::fwrite(data, 1, size, f_) != size)
    throw RunError(tmp_ + ": cannot write the checkpoint: " + sys_error());
  crc_ = crc(crc_, data, size);
  body_ += size;
}

void CheckpointWriter::begin(const std::string &name, uint64_t size) {
  if (open_) throw RunError("checkpoint: section '" + name + "' in a section");
  const uint32_t n = uint32_t(name.size());
  put(&n, sizeof n);
  put(name.data(), n);
  put(&size, sizeof size);
  open_ = true;
  open_left_ = size;
}

void CheckpointWriter::write(const void *data, uint64_t size) {
  if (!open_ || size > open_left_)
    throw RunError("checkpoint: a section is longer than declared");
  put(data, size);
  open_left_ -= size;
}

void CheckpointWriter::end() {
  if (!open_ || open_left_ != 0)
    throw RunError("checkpoint: a section is shorter than declared");
  open_ = false;
}

void CheckpointWriter::section(const std::string &name, const void *data,
                               uint64_t size) {
  begin(name, size);
  write(data, size);
  end();
}

uint64_t CheckpointWriter::commit() {
  Header h{};
  std::memcpy(h.magic, kMagic, sizeof kMagic);
  h.format = kCheckpointFormat;
  h.header_size = kHeaderSize;
  h.body_size = body_;
  h.body_crc = crc_;
  h.header_crc = crc(0, &h, offsetof(Header, header_crc));
  if (std::fflush(f_) != 0 || std::fseek(f_, 0, SEEK_SET) != 0 ||
      std::fwrite(&h, sizeof h, 1, f_) != 1 || std::fflush(f_) != 0 ||
      ::fsync(fileno(f_)) != 0)
    throw RunError(tmp_ + ": cannot write the checkpoint: " + sys_error());
  std::FILE *f = f_;
  f_ = nullptr;
  if (std::fclose(f) != 0) {
    std::remove(tmp_.c_str());
    throw RunError(tmp_ + ": cannot write the checkpoint: " + sys_error());
  }
  if (std::rename(tmp_.c_str(), final_.c_str()) != 0) {
    const std::string why = sys_error();
    std::remove(tmp_.c_str());
    throw RunError(final_ + ": cannot replace the checkpoint: " + why);
  }
  // The rename is durable once the folder is synced.
  const int dfd = ::open(dir_.c_str(), O_RDONLY | O_DIRECTORY);
  if (dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
  return kHeaderSize + body_;
}

// --- reader
// -------------------------------------------------------------------

namespace {

/// What is at `path` when it is not a regular file (or a link to one), for
/// the message that refuses it: a folder, a FIFO or a device is no missing
/// checkpoint.
std::string not_a_file(const std::string &path) {
  std::error_code ec;
  const fs::file_status link = fs::symlink_status(path, ec);
  if (link.type() == fs::file_type::not_found)
    return "no checkpoint (the run has not written one)";
  std::string what;
  if (fs::is_symlink(link)) {
    const fs::path target = fs::read_symlink(path, ec);
    what = "a symbolic link to " + target.string() + ", ";
  }
  switch (fs::status(path, ec).type()) {
    case fs::file_type::not_found:
      return what + "which does not exist: no checkpoint";
    case fs::file_type::directory:
      return what + "a folder, not a checkpoint file";
    case fs::file_type::fifo:
      return what + "a FIFO (named pipe), not a checkpoint file";
    case fs::file_type::character:
    case fs::file_type::block:
      return what + "a device, not a checkpoint file";
    case fs::file_type::socket:
      return what + "a socket, not a checkpoint file";
    default:
      return what + "not a regular file, so not a checkpoint";
  }
}

}  // namespace

CheckpointReader::CheckpointReader(const std::string &path, const char *purpose)
    : path_(path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec))
    throw ConfigError(path + ": " + not_a_file(path));
  f_ = std::fopen(path.c_str(), "rb");
  if (!f_)
    throw ConfigError(path + ": cannot read the checkpoint: " + sys_error());
  const uint64_t file_size = fs::file_size(path, ec);
  Header h{};
  if (file_size < kHeaderSize || std::fread(&h, sizeof h, 1, f_) != 1)
    throw ConfigError(path + ": not a vmfer checkpoint (shorter than its " +
                      std::to_string(kHeaderSize) + "-byte header)");
  if (std::memcmp(h.magic, kMagic, sizeof kMagic) != 0)
    throw ConfigError(path + ": not a vmfer checkpoint (wrong magic)");
  if (h.header_crc != crc(0, &h, offsetof(Header, header_crc)))
    throw ConfigError(path + ": the checkpoint header is corrupted (checksum)");
  if (h.format != kCheckpointFormat)
    throw ConfigError(path + ": checkpoint format " + std::to_string(h.format) +
                      ", but this vmfer reads format " +
                      std::to_string(kCheckpointFormat) +
                      " only; resume it with the vmfer that wrote it");
  if (h.header_size != kHeaderSize)
    throw ConfigError(path + ": the checkpoint header is malformed");
  if (file_size != kHeaderSize + h.body_size)
    throw ConfigError(path +
                      ": the checkpoint is truncated or has trailing "
                      "data (" +
                      std::to_string(file_size) +
                      " bytes, the "
                      "header says " +
                      std::to_string(kHeaderSize + h.body_size) + ")");
  // One pass over the body: the checksum, and the section index.
  std::vector<uint8_t> buf(1 << 20);
  uint32_t c = 0;
  uint64_t pos = 0;
  const auto read_exact = [&](void *out, uint64_t n) {
    if (n > h.body_size - pos || std::fread(out, 1, n, f_) != n)
      throw ConfigError(path +
                        ": the checkpoint's sections run past its end "
                        "(damaged)");
    c = crc(c, out, n);
    pos += n;
  };
  while (pos < h.body_size) {
    uint32_t name_len = 0;
    read_exact(&name_len, sizeof name_len);
    if (name_len == 0 || name_len > kMaxName)
      throw ConfigError(path +
                        ": the checkpoint has a malformed section "
                        "(damaged)");
    std::string name(name_len, '\0');
    read_exact(name.data(), name_len);
    uint64_t size = 0;
    read_exact(&size, sizeof size);
    if (size > h.body_size - pos)
      throw ConfigError(path + ": section '" + name +
                        "' runs past the end "
                        "of the checkpoint (damaged)");
    index_[name] = {kHeaderSize + pos, size};
    for (uint64_t left = size; left;) {
      const uint64_t k = std::min<uint64_t>(left, buf.size());
      read_exact(buf.data(), k);
      left -= k;
    }
  }
  if (c != h.body_crc)
    throw ConfigError(path +
                      ": the checkpoint is corrupted (checksum "
                      "mismatch); it cannot be " +
                      purpose);
}

CheckpointReader::~CheckpointReader() {
  if (f_) std::fclose(f_);
}

uint64_t CheckpointReader::size(const std::string &name) const {
  auto it = index_.find(name);
  if (it == index_.end())
    throw ConfigError(path_ + ": the checkpoint has no section '" + name + "'");
  return it->second.second;
}

void CheckpointReader::read_into(const std::string &name, uint64_t offset,
                                 void *out, uint64_t n) const {
  const uint64_t total = size(name);
  if (offset > total || n > total - offset)
    throw RunError(path_ + ": read past the end of section '" + name + "'");
  const uint64_t at = index_.at(name).first + offset;
  if (n == 0) return;
  if (fseeko(f_, off_t(at), SEEK_SET) != 0 || std::fread(out, 1, n, f_) != n)
    throw RunError(path_ + ": cannot read the checkpoint: " + sys_error());
}

std::vector<uint8_t> CheckpointReader::read(const std::string &name) const {
  std::vector<uint8_t> out(size(name));
  read_into(name, 0, out.data(), out.size());
  return out;
}

// --- helpers for other commands ---------------------------------------------

vmfer_algorithm_setup_t algorithm_setup(const Config &config,
                                        const vmfer_env_spec_t &spec) {
  vmfer_algorithm_setup_t as{};
  as.obs_dim = spec.obs_dim + spec.goal_dim;
  as.action_dim = spec.action_dim;
  as.action_low = spec.action_low;
  as.action_high = spec.action_high;
  as.max_batch_size = uint32_t(config.run.integer("batch_size"));
  as.num_threads = uint32_t(config.run.integer("threads"));
  as.seed = derive(uint64_t(config.run.integer("seed")), kAlgorithm);
  return as;
}

void restore_algorithm(const std::string &run_dir, AlgorithmHandle &alg) {
  const CheckpointReader ck((fs::path(run_dir) / kCheckpointFile).string(),
                            "rendered");
  alg.load(ck.read("algorithm"));
}

}  // namespace vmfer::host
