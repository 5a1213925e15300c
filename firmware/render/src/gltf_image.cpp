#include "gltf_image.h"

#include <fmt/format.h>

#include <algorithm>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace touchshell::render {
namespace {

uint32_t big_endian(std::span<const uint8_t> b, size_t at, int bytes) {
  uint32_t v = 0;
  for (int i = 0; i < bytes; ++i) v = (v << 8) | b[at + static_cast<size_t>(i)];
  return v;
}

}  // namespace

std::optional<cv::Size> encoded_image_size(std::span<const uint8_t> b) {
  static constexpr uint8_t kPng[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (b.size() >= 24 && std::equal(kPng, kPng + 8, b.begin())) {
    // The first chunk is IHDR: width and height, 4 bytes each, big-endian.
    if (b[12] != 'I' || b[13] != 'H' || b[14] != 'D' || b[15] != 'R') return std::nullopt;
    const uint32_t w = big_endian(b, 16, 4), h = big_endian(b, 20, 4);
    if (w > INT32_MAX || h > INT32_MAX) return std::nullopt;
    return cv::Size(static_cast<int>(w), static_cast<int>(h));
  }
  if (b.size() >= 4 && b[0] == 0xFF && b[1] == 0xD8) {
    // Markers after SOI, each FF xx and (but for the standalone ones) a 2-byte length, up to
    // the frame header SOFn: precision, then height and width.
    size_t at = 2;
    while (at + 4 <= b.size()) {
      if (b[at] != 0xFF) return std::nullopt;
      const uint8_t marker = b[at + 1];
      if (marker == 0xFF) {  // fill byte
        ++at;
        continue;
      }
      if (marker == 0x01 || (marker >= 0xD0 && marker <= 0xD7)) {  // no length
        at += 2;
        continue;
      }
      const uint32_t length = big_endian(b, at + 2, 2);
      if (length < 2) return std::nullopt;
      const bool frame = marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC;
      if (frame) {
        if (at + 9 > b.size()) return std::nullopt;
        return cv::Size(static_cast<int>(big_endian(b, at + 7, 2)), static_cast<int>(big_endian(b, at + 5, 2)));
      }
      if (marker == 0xD9 || marker == 0xDA) return std::nullopt;  // end, or scan data before any frame
      at += 2 + length;
    }
  }
  return std::nullopt;
}

Result<cv::Mat> decode_texture(std::span<const uint8_t> data, const std::string& what) {
  const auto fail = [&](const std::string& why) { return make_error(fmt::format("{}: {}", what, why)); };
  const auto pixels = encoded_image_size(data);
  if (!pixels) return fail("not a PNG or JPEG (the two formats glTF allows), or its header is cut short");
  if (pixels->width < 1 || pixels->height < 1 || pixels->width > kMaxTextureSide || pixels->height > kMaxTextureSide) {
    return fail(fmt::format("{} x {} pixels; a texture is 1 to {} pixels a side", pixels->width, pixels->height, kMaxTextureSide));
  }
  cv::Mat decoded;
  try {
    decoded = cv::imdecode(cv::Mat(1, static_cast<int>(data.size()), CV_8UC1, const_cast<uint8_t*>(data.data())), cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    return fail(fmt::format("cannot be decoded: {}", e.what()));
  }
  if (decoded.empty()) return fail("cannot be decoded");
  if (decoded.depth() == CV_16U) decoded.convertTo(decoded, CV_8U, 1.0 / 257);
  if (decoded.depth() != CV_8U) return fail("is not 8 or 16 bits a channel");
  cv::Mat bgra;
  switch (decoded.channels()) {
    case 1: cv::cvtColor(decoded, bgra, cv::COLOR_GRAY2BGRA); break;
    case 3: cv::cvtColor(decoded, bgra, cv::COLOR_BGR2BGRA); break;
    case 4: bgra = decoded; break;
    default: return fail(fmt::format("has {} channels", decoded.channels()));
  }
  return bgra;
}

bool skip_image_decoding(tinygltf::Image*, int, std::string*, std::string*, int, int, const unsigned char*, int, void*) { return true; }

tinygltf::FsCallbacks no_files() {
  tinygltf::FsCallbacks fs{};
  fs.FileExists = [](const std::string&, void*) { return false; };
  fs.ExpandFilePath = [](const std::string& path, void*) { return path; };
  fs.ReadWholeFile = [](std::vector<unsigned char>*, std::string* err, const std::string& path, void*) {
    if (err != nullptr) *err += fmt::format("\"{}\": a head's buffers and images must be inside its .glb\n", path);
    return false;
  };
  fs.WriteWholeFile = [](std::string* err, const std::string&, const std::vector<unsigned char>&, void*) {
    if (err != nullptr) *err += "writing is not done through the reader\n";
    return false;
  };
  return fs;
}

}  // namespace touchshell::render
