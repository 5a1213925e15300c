#pragma once
// Sensing's per-pixel lookup: a camera pixel's projector pixel (PRO2) and viewing confidence,
// as a dense grid per camera (docs/sensing.md#speed).
//
// The lookup table finds a camera pixel's record through its validity bitmap and rank table:
// a bitmap word, a rank, a population count and a 28-byte record scattered over 37 MB. A
// blob's pixels are read along rows, so here they sit side by side: each row keeps the span
// from its first entry to its last, three 16-bit numbers a pixel in the table's own fixed
// point, and answers exactly what LookupTable::camera_pro2 answers.

#include <cstdint>
#include <optional>
#include <vector>

#include "touchshell/core/lookup_table.h"

namespace touchshell::sense {

class CameraToProjector {
 public:
  // Reads every pixel of the table's camera `camera` once (tens of milliseconds for VGA).
  static CameraToProjector of(const LookupTable& lut, int camera);

  // Empty where the table has no entry, or outside the image.
  std::optional<CameraPro2> at(int x, int y) const {
    if (y < 0 || y >= height_) return std::nullopt;
    const Row& row = rows_[static_cast<size_t>(y)];
    const auto i = static_cast<uint32_t>(x - row.x0);  // left of the span wraps past count
    if (x < 0 || i >= row.count) return std::nullopt;
    const Packed& p = packed_[row.first + i];
    if (p.x == kNone) return std::nullopt;
    return CameraPro2{{static_cast<float>(p.x) * step_ - 0.5f, static_cast<float>(p.y) * step_ - 0.5f}, static_cast<float>(p.confidence) / 65535.0f};
  }

  ImageSize size() const { return {width_, height_}; }
  size_t bytes() const { return rows_.size() * sizeof(Row) + packed_.size() * sizeof(Packed); }

 private:
  static constexpr uint16_t kNone = 0xffff;  // never a valid PRO2 in the table's fixed point
  struct Packed {
    uint16_t x = kNone, y = kNone, confidence = 0;
  };
  struct Row {
    uint32_t first = 0;  // into packed_
    int32_t x0 = 0;
    uint32_t count = 0;
  };
  int width_ = 0, height_ = 0;
  float step_ = 1;  // 2^-bits: exact, so that x * step_ is the table's x / 2^bits
  std::vector<Row> rows_;
  std::vector<Packed> packed_;
};

}  // namespace touchshell::sense
