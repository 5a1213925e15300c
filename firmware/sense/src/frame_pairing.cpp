#include "touchshell/sense/frame_pairing.h"

#include <algorithm>
#include <cstdlib>
#include <limits>

namespace touchshell::sense {

std::optional<FramePairing> pair_frames(const std::vector<std::vector<Nanoseconds>>& waiting, Nanoseconds tolerance) {
  if (waiting.empty()) return std::nullopt;
  if (std::any_of(waiting.begin(), waiting.end(), [](const auto& w) { return w.empty(); })) return std::nullopt;
  FramePairing p;
  p.set_time = std::numeric_limits<Nanoseconds>::max();
  for (const auto& w : waiting) p.set_time = std::min(p.set_time, w.back());
  p.chosen.assign(waiting.size(), std::nullopt);
  p.stale.assign(waiting.size(), 0);
  Nanoseconds first = std::numeric_limits<Nanoseconds>::max(), last = std::numeric_limits<Nanoseconds>::min();
  for (size_t c = 0; c < waiting.size(); ++c) {
    const auto& w = waiting[c];
    size_t best = 0;
    for (size_t i = 1; i < w.size(); ++i) {
      if (std::llabs(w[i] - p.set_time) < std::llabs(w[best] - p.set_time)) best = i;
    }
    if (std::llabs(w[best] - p.set_time) <= tolerance) {
      p.chosen[c] = best;
      p.stale[c] = best;  // everything before the chosen frame is older than the set
      first = std::min(first, w[best]);
      last = std::max(last, w[best]);
    } else {
      // None near enough: the frames before the set's time are stale, later ones wait.
      p.stale[c] = static_cast<size_t>(std::count_if(w.begin(), w.end(), [&](Nanoseconds t) { return t < p.set_time; }));
    }
  }
  p.spread = last >= first ? last - first : 0;
  return p;
}

Nanoseconds newest_frames_spread(const std::vector<std::vector<Nanoseconds>>& waiting) {
  Nanoseconds first = std::numeric_limits<Nanoseconds>::max(), last = std::numeric_limits<Nanoseconds>::min();
  for (const auto& w : waiting) {
    if (w.empty()) continue;
    first = std::min(first, w.back());
    last = std::max(last, w.back());
  }
  return last >= first ? last - first : 0;
}

}  // namespace touchshell::sense
