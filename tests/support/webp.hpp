// Reads an animated WebP back with libwebp's own decoder (WebPAnimDecoder,
// libwebpdemux): the canvas size, every frame as RGB and its end time.
#pragma once

#include <webp/demux.h>

#include <cstdint>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>
#include <vector>

namespace vmfer::test {

struct Animation {
  uint32_t width = 0, height = 0, loop_count = 0;
  std::vector<std::vector<uint8_t>> frames;  ///< RGB, top row first
  std::vector<int> end_ms;                   ///< when each frame ends
};

inline Animation decode_webp(const std::string &path) {
  std::ifstream f(path, std::ios::binary);
  const std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(f)),
                                   std::istreambuf_iterator<char>());
  if (bytes.empty()) throw std::runtime_error(path + ": empty or missing");
  WebPData data{bytes.data(), bytes.size()};
  WebPAnimDecoderOptions options;
  if (!WebPAnimDecoderOptionsInit(&options))
    throw std::runtime_error("libwebpdemux: version mismatch");
  options.color_mode = MODE_RGBA;
  WebPAnimDecoder *dec = WebPAnimDecoderNew(&data, &options);
  if (!dec) throw std::runtime_error(path + ": not a WebP animation");
  WebPAnimInfo info;
  Animation a;
  if (!WebPAnimDecoderGetInfo(dec, &info)) {
    WebPAnimDecoderDelete(dec);
    throw std::runtime_error(path + ": unreadable WebP header");
  }
  a.width = info.canvas_width;
  a.height = info.canvas_height;
  a.loop_count = info.loop_count;
  while (WebPAnimDecoderHasMoreFrames(dec)) {
    uint8_t *rgba = nullptr;
    int end = 0;
    if (!WebPAnimDecoderGetNext(dec, &rgba, &end)) {
      WebPAnimDecoderDelete(dec);
      throw std::runtime_error(path + ": frame " +
                               std::to_string(a.frames.size() + 1) +
                               " does not decode");
    }
    std::vector<uint8_t> rgb(std::size_t(a.width) * a.height * 3);
    for (std::size_t i = 0; i < std::size_t(a.width) * a.height; ++i)
      for (int c = 0; c < 3; ++c) rgb[3 * i + c] = rgba[4 * i + c];
    a.frames.push_back(std::move(rgb));
    a.end_ms.push_back(end);
  }
  WebPAnimDecoderDelete(dec);
  if (a.frames.size() != info.frame_count)
    throw std::runtime_error(
        path + ": the header announces " + std::to_string(info.frame_count) +
        " frames, the file holds " + std::to_string(a.frames.size()));
  return a;
}

}  // namespace vmfer::test
