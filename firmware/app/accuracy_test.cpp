#include "touchshell/app/accuracy_test.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace touchshell::app {

std::vector<AccuracyTarget> accuracy_targets(const LookupTable& lut, int count) {
  const ImageSize size = lut.projector_size();
  constexpr int kStep = 16;
  std::vector<AccuracyTarget> candidates;
  for (int y = kStep / 2; y < size.height; y += kStep) {
    for (int x = kStep / 2; x < size.width; x += kStep) {
      const auto sample = lut.projector(x, y);
      if (!sample) continue;
      const auto seen = std::count_if(sample->cam2.begin(), sample->cam2.end(), [](const auto& c) { return c.has_value(); });
      if (seen < 2) continue;
      // The surface's scale: the next pixel's point, where there is one.
      double scale = 0;
      if (const auto right = lut.projector(x + 1, y)) scale = (right->gfx3 - sample->gfx3).norm();
      candidates.push_back({Eigen::Vector2d(x, y), sample->gfx3, scale});
    }
  }
  std::vector<AccuracyTarget> chosen;
  if (candidates.empty() || count <= 0) return chosen;
  Eigen::Vector2d middle = Eigen::Vector2d::Zero();
  for (const auto& c : candidates) middle += c.pro2;
  middle /= static_cast<double>(candidates.size());
  std::vector<double> distance(candidates.size(), std::numeric_limits<double>::infinity());
  size_t pick = 0;
  for (size_t i = 0; i < candidates.size(); ++i) {
    if ((candidates[i].pro2 - middle).squaredNorm() < (candidates[pick].pro2 - middle).squaredNorm()) pick = i;
  }
  while (static_cast<int>(chosen.size()) < count) {
    chosen.push_back(candidates[pick]);
    for (size_t i = 0; i < candidates.size(); ++i) distance[i] = std::min(distance[i], (candidates[i].pro2 - candidates[pick].pro2).norm());
    pick = static_cast<size_t>(std::max_element(distance.begin(), distance.end()) - distance.begin());
    if (distance[pick] <= 0) break;  // every candidate is taken
  }
  return chosen;
}

nlohmann::json AccuracyResult::to_json() const {
  nlohmann::json j{{"target", {target.pro2.x(), target.pro2.y()}}, {"missed", missed}};
  if (!missed) {
    j["detected"] = {detected_pro2.x(), detected_pro2.y()};
    j["error_px"] = error_px;
    j["error_mm"] = error_mm;
  }
  return j;
}

nlohmann::json accuracy_summary(const std::vector<AccuracyResult>& results) {
  std::vector<double> mm;
  double px = 0;
  int missed = 0;
  for (const auto& r : results) {
    if (r.missed) {
      ++missed;
      continue;
    }
    mm.push_back(r.error_mm);
    px += r.error_px;
  }
  nlohmann::json j{{"targets", results.size()}, {"missed", missed}};
  if (mm.empty()) return j;
  std::sort(mm.begin(), mm.end());
  double sum = 0;
  for (double e : mm) sum += e;
  j["mean_mm"] = sum / static_cast<double>(mm.size());
  j["p95_mm"] = mm[std::min(mm.size() - 1, static_cast<size_t>(std::ceil(0.95 * static_cast<double>(mm.size()))) - 1)];
  j["max_mm"] = mm.back();
  j["mean_px"] = px / static_cast<double>(mm.size());
  return j;
}

AccuracyTest::AccuracyTest(std::vector<AccuracyTarget> targets, Nanoseconds start, AccuracyTestOptions options)
    : targets_(std::move(targets)), options_(options), since_(start) {}

const AccuracyTarget* AccuracyTest::current() const { return done() ? nullptr : &targets_[next_]; }

void AccuracyTest::touched(Nanoseconds t, const Eigen::Vector2d& pro2, const Eigen::Vector3f& gfx3) {
  if (done() || pending_ || t < since_ + static_cast<Nanoseconds>(options_.show_s * 1e9)) return;
  AccuracyResult r;
  r.target = targets_[next_];
  r.missed = false;
  r.detected_pro2 = pro2;
  r.detected_gfx3 = gfx3;
  r.error_px = (pro2 - r.target.pro2).norm();
  r.error_mm = static_cast<double>((gfx3 - r.target.gfx3).norm());
  pending_ = r;
  touched_at_ = t;
}

bool AccuracyTest::advance(Nanoseconds now) {
  if (done()) return false;
  const bool settled = pending_ && now >= touched_at_ + static_cast<Nanoseconds>(options_.settle_s * 1e9);
  const bool timed_out = !pending_ && now >= since_ + static_cast<Nanoseconds>(options_.timeout_s * 1e9);
  if (!settled && !timed_out) return false;
  if (settled) {
    results_.push_back(*pending_);
  } else {
    AccuracyResult miss;
    miss.target = targets_[next_];
    results_.push_back(miss);
  }
  pending_.reset();
  ++next_;
  since_ = now;
  return true;
}

}  // namespace touchshell::app
