// Checkpoints: one file, RUN_DIR/checkpoint.vmfer, that holds everything a
// run is, so that `vmfer train --resume` continues it bit-identically.
//
// File format (little-endian), version kCheckpointFormat:
//
//   header  32 bytes   magic "VMFERCKP", u32 format, u32 header size (32),
//                      u64 body size, u32 CRC-32 of the body, u32 CRC-32 of
//                      the first 28 header bytes
//   body    sections   each: u32 name length, name, u64 size, size bytes
//
// Sections: "manifest" (TOML: format, step, steps, the plugins' ids,
// versions and libraries), "config" (the resolved configuration, TOML),
// "host" (counters, host generators, metric accumulators, the CSV rows up to
// the checkpoint), "replay", "hindsight" (goal tasks), and one opaque blob
// per plugin instance: "env", "eval_env", "algorithm", "critic_sampler",
// "actor_sampler" (when the actor has its own sampler).
//
// Writing is atomic: the file is written as checkpoint.vmfer.tmp.PID.N in the
// run folder, flushed and fsync'ed, renamed over the previous checkpoint, and
// the folder is fsync'ed. A reader checks the whole body's checksum before
// it restores anything.
#pragma once

#include <cstdint>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include <vmfer/vmfer.h>

#include "core/config.hpp"
#include "core/instances.hpp"

namespace vmfer::host {

/// The file name of a run folder's checkpoint.
inline constexpr const char *kCheckpointFile = "checkpoint.vmfer";
/// The current format version; files of any other version are refused.
inline constexpr uint32_t kCheckpointFormat = 1;

/// Host state as bytes: fixed-width values and length-prefixed arrays.
class StateOut {
 public:
  template <class T>
  void put(const T &v) {
    raw(&v, sizeof v);
  }
  void raw(const void *p, std::size_t n);
  void put_string(const std::string &s);
  template <class T>
  void put_vector(const std::vector<T> &v) {
    put<uint64_t>(v.size());
    raw(v.data(), v.size() * sizeof(T));
  }
  const std::vector<uint8_t> &bytes() const { return bytes_; }

 private:
  std::vector<uint8_t> bytes_;
};

/// Reads what StateOut wrote; throws RunError naming `what` on a short read.
class StateIn {
 public:
  StateIn(const std::vector<uint8_t> &bytes, std::string what)
      : p_(bytes.data()),
        end_(bytes.data() + bytes.size()),
        what_(std::move(what)) {}
  template <class T>
  T get() {
    T v;
    raw(&v, sizeof v);
    return v;
  }
  void raw(void *p, std::size_t n);
  std::string get_string();
  template <class T>
  std::vector<T> get_vector() {
    const uint64_t n = get<uint64_t>();
    if (n > uint64_t(end_ - p_) / sizeof(T)) short_read();
    std::vector<T> v(n);
    raw(v.data(), n * sizeof(T));
    return v;
  }
  /// Throws unless every byte was read.
  void finish() const;

 private:
  [[noreturn]] void short_read() const;
  const uint8_t *p_, *end_;
  std::string what_;
};

/// Streams sections into RUN_DIR/checkpoint.vmfer.tmp.PID.N; commit() makes it
/// the run's checkpoint. Destroying an uncommitted writer removes the
/// temporary file and leaves the previous checkpoint as it was.
class CheckpointWriter {
 public:
  explicit CheckpointWriter(const std::string &run_dir);
  ~CheckpointWriter();
  CheckpointWriter(const CheckpointWriter &) = delete;
  CheckpointWriter &operator=(const CheckpointWriter &) = delete;

  void section(const std::string &name, const void *data, uint64_t size);
  void section(const std::string &name, const std::vector<uint8_t> &bytes) {
    section(name, bytes.data(), bytes.size());
  }
  /// A section written in pieces: begin(name, size), write()... , end().
  void begin(const std::string &name, uint64_t size);
  void write(const void *data, uint64_t size);
  void end();
  /// Writes the header, syncs, renames over the checkpoint. Returns bytes.
  uint64_t commit();

 private:
  void put(const void *data, uint64_t size);
  std::string tmp_, final_, dir_;
  std::FILE *f_ = nullptr;
  uint64_t body_ = 0, open_left_ = 0;
  bool open_ = false;
  uint32_t crc_ = 0;
};

/// A checkpoint file, verified (header, size, checksum) on open.
class CheckpointReader {
 public:
  /// Throws ConfigError with the file and what is wrong with it; a damaged
  /// file's message says that the run cannot be `purpose` ("resumed",
  /// "rendered").
  explicit CheckpointReader(const std::string &path,
                            const char *purpose = "resumed");
  ~CheckpointReader();
  CheckpointReader(const CheckpointReader &) = delete;
  CheckpointReader &operator=(const CheckpointReader &) = delete;

  const std::string &path() const { return path_; }
  bool has(const std::string &name) const { return index_.count(name) != 0; }
  uint64_t size(const std::string &name) const;
  /// The whole section; throws ConfigError when it is missing.
  std::vector<uint8_t> read(const std::string &name) const;
  /// Reads bytes [offset, offset + n) of a section into out.
  void read_into(const std::string &name, uint64_t offset, void *out,
                 uint64_t n) const;

 private:
  std::string path_;
  std::FILE *f_ = nullptr;
  std::map<std::string, std::pair<uint64_t, uint64_t>> index_;  // off, size
};

/// The algorithm setup the trainer creates its algorithm with, for a
/// configuration and the training environment's spec.
vmfer_algorithm_setup_t algorithm_setup(const Config &config,
                                        const vmfer_env_spec_t &spec);

/// Loads the algorithm state saved in RUN_DIR/checkpoint.vmfer into alg,
/// which must have been created from the run's configuration (for `vmfer
/// render`: a damaged file "cannot be rendered"). Throws ConfigError (no or
/// unreadable checkpoint) or RunError.
void restore_algorithm(const std::string &run_dir, AlgorithmHandle &alg);

}  // namespace vmfer::host
