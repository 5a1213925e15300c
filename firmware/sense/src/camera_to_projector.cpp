#include "touchshell/sense/camera_to_projector.h"

#include <cmath>

namespace touchshell::sense {

CameraToProjector CameraToProjector::of(const LookupTable& lut, int camera) {
  CameraToProjector out;
  const ImageSize size = lut.camera_size(camera);
  out.width_ = size.width;
  out.height_ = size.height;
  const float scale = std::ldexp(1.0f, static_cast<int>(lut.pro2_subpixel_bits()));
  out.step_ = 1.0f / scale;
  out.rows_.resize(static_cast<size_t>(std::max(0, size.height)));
  for (int y = 0; y < size.height; ++y) {
    int x0 = -1, x1 = -1;
    for (int x = 0; x < size.width; ++x) {
      if (lut.camera_pro2(camera, x, y)) x0 = x0 < 0 ? x : x0, x1 = x;
    }
    Row& row = out.rows_[static_cast<size_t>(y)];
    row.first = static_cast<uint32_t>(out.packed_.size());
    if (x0 < 0) continue;
    row.x0 = x0;
    row.count = static_cast<uint32_t>(x1 - x0 + 1);
    for (int x = x0; x <= x1; ++x) {
      Packed p;
      if (const auto s = lut.camera_pro2(camera, x, y)) {
        // The table's own numbers back: (pixel + 0.5) * 2^bits and confidence * 65535 are
        // whole numbers, and these floats hold them exactly.
        p.x = static_cast<uint16_t>(std::lround((s->pro2.x() + 0.5f) * scale));
        p.y = static_cast<uint16_t>(std::lround((s->pro2.y() + 0.5f) * scale));
        p.confidence = static_cast<uint16_t>(std::lround(s->confidence * 65535.0f));
      }
      out.packed_.push_back(p);
    }
  }
  out.packed_.shrink_to_fit();
  return out;
}

}  // namespace touchshell::sense
