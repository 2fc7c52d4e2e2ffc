// In-memory vmfer_ostream / vmfer_istream (vmfer/stream.h), for state
// round trips (conformance checks, checkpoints).
#pragma once

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <vector>

#include <vmfer/stream.h>

namespace vmfer::host {

class MemoryOStream {
 public:
  MemoryOStream() : c_{this, &write} {}
  const vmfer_ostream_t *c() const { return &c_; }
  const std::vector<uint8_t> &bytes() const { return bytes_; }

 private:
  static int64_t write(const vmfer_ostream_t *s, const void *buf, uint64_t n) {
    auto *self = static_cast<MemoryOStream *>(s->ctx);
    if (n && !buf) return -1;
    const auto *p = static_cast<const uint8_t *>(buf);
    self->bytes_.insert(self->bytes_.end(), p, p + n);
    return int64_t(n);
  }
  vmfer_ostream_t c_;
  std::vector<uint8_t> bytes_;
};

class MemoryIStream {
 public:
  explicit MemoryIStream(const std::vector<uint8_t> &bytes)
      : bytes_(bytes), c_{this, &read} {}
  const vmfer_istream_t *c() const { return &c_; }

 private:
  static int64_t read(const vmfer_istream_t *s, void *buf, uint64_t n) {
    auto *self = static_cast<MemoryIStream *>(s->ctx);
    if (n && !buf) return -1;
    const uint64_t left = self->bytes_.size() - self->pos_;
    const uint64_t k = std::min(n, left);
    if (k) std::memcpy(buf, self->bytes_.data() + self->pos_, k);
    self->pos_ += k;
    return int64_t(k);
  }
  const std::vector<uint8_t> &bytes_;
  uint64_t pos_ = 0;
  vmfer_istream_t c_;
};

}  // namespace vmfer::host
