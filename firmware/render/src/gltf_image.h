#pragma once
// How a glTF head's textures are decoded (gltf_content.cpp).
//
// tinygltf would decode each image itself, with stb_image, from its buffer view's range
// without checking that range against the buffer: under the glTF fuzzer a view longer than
// its buffer made stb_image read past the buffer's end (docs/fuzzing.md). So tinygltf is told
// to decode nothing (skip_image_decoding), and the reader takes each texture's bytes from a
// buffer view it has bounds-checked and decodes them here: PNG and JPEG only (the two formats
// glTF allows), their sizes read from their headers and bounded first, so that a header
// claiming a huge image allocates nothing, then OpenCV's decoders (libpng and
// libjpeg-turbo, which OSS-Fuzz keeps fuzzed).

#include <tiny_gltf.h>

#include <cstdint>
#include <opencv2/core.hpp>
#include <optional>
#include <span>
#include <string>

#include "touchshell/core/result.h"

namespace touchshell::render {

inline constexpr int kMaxTextureSide = 8192;

// The size from a PNG's IHDR or a JPEG's frame header; empty for anything else, or a header
// cut short.
std::optional<cv::Size> encoded_image_size(std::span<const uint8_t> bytes);

// The image as 8-bit BGRA; the error names `what` and what is wrong.
Result<cv::Mat> decode_texture(std::span<const uint8_t> bytes, const std::string& what);

// tinygltf's LoadImageDataFunction that decodes nothing and succeeds.
bool skip_image_decoding(tinygltf::Image* image, int index, std::string* err, std::string* warn, int required_width, int required_height,
                         const unsigned char* bytes, int size, void* user_data);

// tinygltf's file callbacks that find and read no file: a head is one .glb, and its buffers
// and images cannot name other files on the box.
tinygltf::FsCallbacks no_files();

}  // namespace touchshell::render
