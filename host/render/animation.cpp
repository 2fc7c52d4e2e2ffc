#include "render/animation.hpp"

#include <webp/encode.h>
#include <webp/mux.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>

#include "core/errors.hpp"

namespace vmfer::host {

namespace {
WebPAnimEncoder *enc(void *p) { return static_cast<WebPAnimEncoder *>(p); }
}  // namespace

AnimationWriter::AnimationWriter(uint32_t width, uint32_t height, float quality)
    : width_(width), height_(height), quality_(quality) {
  WebPAnimEncoderOptions options;
  if (!WebPAnimEncoderOptionsInit(&options))
    throw RunError("libwebp: the library does not match its headers");
  options.anim_params.loop_count = 0;  // loop forever
  encoder_ = WebPAnimEncoderNew(int(width), int(height), &options);
  if (!encoder_)
    throw RunError("libwebp: cannot start an animation of " +
                   std::to_string(width) + "x" + std::to_string(height));
}

AnimationWriter::~AnimationWriter() { WebPAnimEncoderDelete(enc(encoder_)); }

void AnimationWriter::add(const uint8_t *rgb, int64_t start_ms) {
  if (start_ms < last_ms_ || start_ms > std::numeric_limits<int>::max())
    throw RunError("animation: frame times must not decrease");
  WebPConfig config;
  WebPPicture picture;
  if (!WebPConfigInit(&config) || !WebPPictureInit(&picture))
    throw RunError("libwebp: the library does not match its headers");
  config.quality = quality_;
  picture.use_argb = 1;
  picture.width = int(width_);
  picture.height = int(height_);
  const bool imported =
      WebPPictureImportRGB(&picture, rgb, int(width_) * 3) != 0;
  const bool added =
      imported &&
      WebPAnimEncoderAdd(enc(encoder_), &picture, int(start_ms), &config) != 0;
  WebPPictureFree(&picture);
  if (!added)
    throw RunError(
        std::string("libwebp: cannot add frame ") +
        std::to_string(frames_ + 1) + ": " +
        (imported ? WebPAnimEncoderGetError(enc(encoder_)) : "out of memory"));
  ++frames_;
  last_ms_ = start_ms;
}

uint64_t AnimationWriter::finish(int64_t end_ms, const std::string &path) {
  if (end_ms < last_ms_ || end_ms > std::numeric_limits<int>::max())
    throw RunError("animation: the end time is before the last frame");
  WebPData data;
  WebPDataInit(&data);
  if (!WebPAnimEncoderAdd(enc(encoder_), nullptr, int(end_ms), nullptr) ||
      !WebPAnimEncoderAssemble(enc(encoder_), &data)) {
    WebPDataClear(&data);
    throw RunError(std::string("libwebp: cannot assemble the animation: ") +
                   WebPAnimEncoderGetError(enc(encoder_)));
  }
  const std::string tmp = path + ".tmp";
  std::FILE *f = std::fopen(tmp.c_str(), "wb");
  const bool written =
      f && std::fwrite(data.bytes, 1, data.size, f) == data.size;
  int err = errno;
  const bool closed = f && std::fclose(f) == 0;
  if (written && !closed) err = errno;
  const uint64_t size = data.size;
  WebPDataClear(&data);
  std::error_code ec;
  if (!written || !closed) {
    std::filesystem::remove(tmp, ec);
    throw RunError(path +
                   ": cannot write the animation: " + std::strerror(err));
  }
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    const std::string why = ec.message();
    std::filesystem::remove(tmp, ec);
    throw RunError(path + ": cannot write the animation: " + why);
  }
  return size;
}

}  // namespace vmfer::host
