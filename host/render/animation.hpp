// Animated WebP files from RGB frames, encoded by libwebp's WebPAnimEncoder
// (Debian's libwebp-dev): what `vmfer render` writes.
#pragma once

#include <cstdint>
#include <string>

namespace vmfer::host {

/// Collects frames of one size and writes them as one looping animated
/// WebP. Each frame has a start time in milliseconds (non-decreasing); a
/// frame is shown until the next one starts, the last until finish()'s end
/// time. libwebp stores a frame identical to the previous one by extending
/// the previous frame's duration.
class AnimationWriter {
 public:
  /// quality: libwebp's lossy quality, 0 (smallest) to 100 (best).
  AnimationWriter(uint32_t width, uint32_t height, float quality = 80.0f);
  ~AnimationWriter();
  AnimationWriter(const AnimationWriter &) = delete;
  AnimationWriter &operator=(const AnimationWriter &) = delete;

  /// Adds a frame: width * height * 3 bytes, RGB, top row first. Throws
  /// RunError when libwebp refuses it.
  void add(const uint8_t *rgb, int64_t start_ms);
  /// Writes the animation to path (through path.tmp, renamed when complete)
  /// and returns its size in bytes. Throws RunError.
  uint64_t finish(int64_t end_ms, const std::string &path);

  uint64_t frames() const { return frames_; }

 private:
  uint32_t width_, height_;
  float quality_;
  void *encoder_ = nullptr;  // WebPAnimEncoder
  uint64_t frames_ = 0;
  int64_t last_ms_ = 0;
};

}  // namespace vmfer::host
