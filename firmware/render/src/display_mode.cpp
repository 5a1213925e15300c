#include "touchshell/render/display_mode.h"

#include <fmt/format.h>

#include <cmath>

namespace touchshell::render {

std::optional<ModeChoice> choose_mode(const std::vector<DisplayMode>& offered, ImageSize requested, double requested_hz) {
  if (offered.empty()) return std::nullopt;
  const std::string wanted = fmt::format("{}x{} at {:g} Hz", requested.width, requested.height, requested_hz);
  // The requested size at the requested rate; failing the rate, the requested size at its
  // fastest rate.
  std::optional<size_t> same_size;
  for (size_t i = 0; i < offered.size(); ++i) {
    const DisplayMode& m = offered[i];
    if (m.width != requested.width || m.height != requested.height) continue;
    if (std::abs(m.refresh_hz - requested_hz) <= 0.5) return ModeChoice{i, "requested"};
    if (!same_size || m.refresh_hz > offered[*same_size].refresh_hz) same_size = i;
  }
  if (same_size) {
    return ModeChoice{*same_size, fmt::format("requested size at {:g} Hz ({} was not offered)", offered[*same_size].refresh_hz, wanted)};
  }
  for (size_t i = 0; i < offered.size(); ++i) {
    if (offered[i].preferred) return ModeChoice{i, fmt::format("preferred ({} was not offered)", wanted)};
  }
  size_t largest = 0;
  for (size_t i = 1; i < offered.size(); ++i) {
    const auto area = [&](size_t k) { return static_cast<long>(offered[k].width) * offered[k].height; };
    if (area(i) > area(largest) || (area(i) == area(largest) && offered[i].refresh_hz > offered[largest].refresh_hz)) largest = i;
  }
  return ModeChoice{largest, fmt::format("largest ({} was not offered and none is preferred)", wanted)};
}

}  // namespace touchshell::render
