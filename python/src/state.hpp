// The byte strings of save() and load(): a tag naming what saved them, then
// fixed-size fields, arrays and length-prefixed blobs (the sampler plugins'
// own states), read back with every length checked.
#pragma once

#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "core/errors.hpp"

namespace vmfer::py {

class StateWriter {
 public:
  explicit StateWriter(const std::string &tag) { text(tag); }
  template <class T>
  void put(const T &v) {
    raw(&v, sizeof v);
  }
  void raw(const void *p, std::size_t n) {
    const auto *b = static_cast<const uint8_t *>(p);
    bytes.insert(bytes.end(), b, b + n);
  }
  void text(const std::string &s) {
    put(uint64_t(s.size()));
    raw(s.data(), s.size());
  }
  void blob(const std::vector<uint8_t> &b) {
    put(uint64_t(b.size()));
    raw(b.data(), b.size());
  }
  std::vector<uint8_t> bytes;
};

/// Reads what a StateWriter wrote; a short or foreign string is a
/// ConfigError naming `what`.
class StateReader {
 public:
  StateReader(const std::vector<uint8_t> &b, const std::string &tag,
              std::string what)
      : b_(b), what_(std::move(what)) {
    if (b_.size() < 8 || text() != tag)
      throw host::ConfigError(what_ + ": not a state saved by " + tag);
  }
  template <class T>
  T get() {
    T v;
    raw(&v, sizeof v);
    return v;
  }
  void raw(void *p, std::size_t n) {
    if (n > b_.size() - at_)
      throw host::ConfigError(what_ + ": the state is cut short");
    std::memcpy(p, b_.data() + at_, n);
    at_ += n;
  }
  std::string text() {
    const uint64_t n = get<uint64_t>();
    if (n > b_.size() - at_)
      throw host::ConfigError(what_ + ": the state is cut short");
    std::string s(reinterpret_cast<const char *>(b_.data() + at_), n);
    at_ += n;
    return s;
  }
  std::vector<uint8_t> blob() {
    const uint64_t n = get<uint64_t>();
    if (n > b_.size() - at_)
      throw host::ConfigError(what_ + ": the state is cut short");
    std::vector<uint8_t> out(b_.begin() + long(at_),
                             b_.begin() + long(at_ + n));
    at_ += n;
    return out;
  }
  void finish() const {
    if (at_ != b_.size())
      throw host::ConfigError(what_ + ": the state has trailing bytes");
  }

 private:
  const std::vector<uint8_t> &b_;
  std::string what_;
  std::size_t at_ = 0;
};

}  // namespace vmfer::py
