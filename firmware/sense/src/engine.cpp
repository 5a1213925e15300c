#include "touchshell/sense/engine.h"

#include <fmt/format.h>

#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

namespace touchshell::sense {
namespace {

// Reads `key` of `object` into `value` when present; the number must lie in [lo, hi].
template <typename T>
Status read_number(const nlohmann::json& object, const std::string& where, const char* key, double lo, double hi, T& value) {
  if (!object.contains(key)) return {};
  const nlohmann::json& v = object[key];
  if (!v.is_number()) return make_error(fmt::format("{}.{}: expected a number", where, key));
  const double d = v.get<double>();
  if (!(d >= lo && d <= hi)) return make_error(fmt::format("{}.{}: {} is out of range ({} to {})", where, key, d, lo, hi));
  if constexpr (std::is_integral_v<T>) {
    if (d != std::floor(d)) return make_error(fmt::format("{}.{}: expected a whole number", where, key));
  }
  value = static_cast<T>(d);
  return {};
}

Status only_keys(const nlohmann::json& object, const std::string& where, std::initializer_list<const char*> keys) {
  if (!object.is_object()) return make_error(fmt::format("{}: expected an object", where));
  for (const auto& [name, value] : object.items()) {
    bool known = false;
    for (const char* k : keys) known = known || name == k;
    if (!known) return make_error(fmt::format("{}.{}: unknown setting (see docs/sensing.md)", where, name));
  }
  return {};
}

}  // namespace

Status SensingOptions::check() const {
  if (auto s = background.check(); !s) return s;
  if (auto s = blobs.check(); !s) return s;
  if (auto s = fusion.check(); !s) return s;
  if (auto s = tracking.check(); !s) return s;
  if (grid_scale < 1 || grid_scale > 64) return make_error("sensing: grid_scale must be 1 to 64");
  if (adapt_every < 0 || background_frames < 2) return make_error("sensing: adapt_every must be at least 0 and background_frames at least 2");
  return {};
}

Result<SensingOptions> sensing_options_from_json(const nlohmann::json& settings, const std::string& source) {
  SensingOptions o;
  const std::string& w = source;
  if (auto s = only_keys(settings, w, {"grid_scale", "background", "blobs", "fusion", "tracking"}); !s) return s.error();
  if (auto s = read_number(settings, w, "grid_scale", 1, 64, o.grid_scale); !s) return s.error();
  if (settings.contains("background")) {
    const auto& b = settings["background"];
    const std::string wb = w + ".background";
    if (auto s = only_keys(b, wb, {"sigma_factor", "min_threshold_dn", "adapt_rate", "adapt_every", "frames"}); !s) return s.error();
    for (auto s : {read_number(b, wb, "sigma_factor", 0.5, 100, o.background.sigma_factor),
                   read_number(b, wb, "min_threshold_dn", 1, 254, o.background.min_threshold_dn),
                   read_number(b, wb, "adapt_rate", 0, 1, o.background.adapt_rate),
                   read_number(b, wb, "adapt_every", 0, 1e6, o.adapt_every), read_number(b, wb, "frames", 2, 1000, o.background_frames)}) {
      if (!s) return s.error();
    }
  }
  if (settings.contains("blobs")) {
    const auto& b = settings["blobs"];
    const std::string wb = w + ".blobs";
    if (auto s = only_keys(b, wb, {"min_area_px", "max_area_px", "split_prominence", "split_prominence_dn"}); !s) return s.error();
    for (auto s : {read_number(b, wb, "min_area_px", 1, 1e7, o.blobs.min_area_px), read_number(b, wb, "max_area_px", 1, 1e7, o.blobs.max_area_px),
                   read_number(b, wb, "split_prominence", 0, 1, o.blobs.split_prominence),
                   read_number(b, wb, "split_prominence_dn", 0, 255, o.blobs.split_prominence_dn)}) {
      if (!s) return s.error();
    }
  }
  if (settings.contains("fusion")) {
    const auto& f = settings["fusion"];
    const std::string wf = w + ".fusion";
    if (auto s = only_keys(f, wf, {"agreement_weights", "min_confidence", "min_cameras", "join_mm", "min_peak_ratio", "keep_peak_ratio", "max_disparity_mm"}); !s) {
      return s.error();
    }
    if (f.contains("agreement_weights")) {
      const auto& a = f["agreement_weights"];
      if (!a.is_array() || a.empty() || a.size() > kMaxLutCameras) {
        return make_error(fmt::format("{}.agreement_weights: expected 1 to {} numbers, for 1, 2, ... agreeing cameras", wf, kMaxLutCameras));
      }
      for (size_t c = 1; c <= kMaxLutCameras; ++c) {
        const nlohmann::json& v = a[std::min(c, a.size()) - 1];  // the last weight repeats
        if (!v.is_number() || !(v.get<double>() >= 0)) return make_error(fmt::format("{}.agreement_weights: weights must be numbers ≥ 0", wf));
        o.fusion.agreement_weight[c] = v.get<double>();
      }
    }
    for (auto s : {read_number(f, wf, "min_confidence", 0, 2, o.fusion.min_confidence), read_number(f, wf, "join_mm", 0.1, 1000, o.fusion.join_mm),
                   read_number(f, wf, "min_cameras", 1, kMaxLutCameras, o.fusion.min_cameras),
                   read_number(f, wf, "min_peak_ratio", 0, 100, o.fusion.min_peak_ratio),
                   read_number(f, wf, "keep_peak_ratio", 0, 100, o.fusion.keep_peak_ratio),
                   read_number(f, wf, "max_disparity_mm", 0, 1000, o.fusion.max_disparity_mm)}) {
      if (!s) return s.error();
    }
  }
  if (settings.contains("tracking")) {
    const auto& t = settings["tracking"];
    const std::string wt = w + ".tracking";
    if (auto s = only_keys(t, wt, {"gate_mm", "frames_to_up", "max_unseen_s", "min_cutoff_hz", "beta_per_mm", "derivative_cutoff_hz"}); !s) return s.error();
    for (auto s : {read_number(t, wt, "gate_mm", 0.1, 1000, o.tracking.gate_mm), read_number(t, wt, "frames_to_up", 1, 1000, o.tracking.frames_to_up),
                   read_number(t, wt, "max_unseen_s", 0.001, 60, o.tracking.max_unseen_s),
                   read_number(t, wt, "min_cutoff_hz", 0.001, 1000, o.tracking.smoothing.min_cutoff_hz),
                   read_number(t, wt, "beta_per_mm", 0, 1000, o.tracking.smoothing.beta_per_mm),
                   read_number(t, wt, "derivative_cutoff_hz", 0.001, 1000, o.tracking.smoothing.derivative_cutoff_hz)}) {
      if (!s) return s.error();
    }
  }
  if (auto s = o.check(); !s) return make_error(fmt::format("{}: {}", source, s.error().message));
  return o;
}

SensingEngine::SensingEngine(std::shared_ptr<const LookupTable> lut, const SensingOptions& options)
    : lut_(std::move(lut)), options_(options), grid_(ProjectorGrid::for_table(*lut_, options.grid_scale)), tracker_(options.tracking) {
  for (int c = 0; c < lut_->camera_count(); ++c) pixels_.push_back(CameraToProjector::of(*lut_, c));
}

Result<SensingEngine> SensingEngine::create(std::shared_ptr<const LookupTable> lut, const SensingOptions& options) {
  if (!lut) return make_error("sensing: no lookup table");
  if (auto s = options.check(); !s) return s.error();
  return SensingEngine(std::move(lut), options);
}

Status SensingEngine::learn_background(const std::vector<std::vector<cv::Mat>>& frames) {
  if (frames.size() != static_cast<size_t>(camera_count())) {
    return make_error(fmt::format("sensing: background frames for {} cameras; the lookup table has {}", frames.size(), camera_count()));
  }
  std::vector<BackgroundModel> learnt;
  for (size_t c = 0; c < frames.size(); ++c) {
    auto m = BackgroundModel::learn(frames[c], options_.background);
    if (!m) return make_error(fmt::format("camera {}: {}", c, m.error().message));
    const ImageSize expected = lut_->camera_size(static_cast<int>(c));
    if (m->size().width != expected.width || m->size().height != expected.height) {
      return make_error(fmt::format("camera {}: frames are {}x{}, the lookup table's camera {}x{}", c, m->size().width, m->size().height,
                                    expected.width, expected.height));
    }
    learnt.push_back(std::move(*m));
  }
  backgrounds_ = std::move(learnt);  // all or nothing
  tracker_.reset();
  return {};
}

Result<FrameSetResult> SensingEngine::process(std::span<const cv::Mat> frames, Nanoseconds timestamp) {
  if (!has_background()) return make_error("sensing: no background yet (capture one with no touch present)");
  if (frames.size() != backgrounds_.size()) {
    return make_error(fmt::format("sensing: {} frames for {} cameras", frames.size(), backgrounds_.size()));
  }
  std::vector<ProjectedBlob> blobs;
  const bool adapt_now = options_.adapt_every > 0 && ++frame_sets_ % static_cast<uint64_t>(options_.adapt_every) == 0;
  for (size_t c = 0; c < frames.size(); ++c) {
    if (frames[c].empty()) continue;  // a camera left out of this frame set: the others sense
    auto seg = segment(frames[c], backgrounds_[c], options_.blobs);
    if (!seg) return make_error(fmt::format("camera {}: {}", c, seg.error().message));
    for (const Blob& b : seg->blobs) {
      if (auto p = project_blob(b, static_cast<int>(c), pixels_[c], *lut_, grid_)) blobs.push_back(std::move(*p));
    }
    if (adapt_now) {
      // The faint rim around a touch, 4 pixels each way, stays out of the background too
      // (one 9 x 9 square, which OpenCV runs as a row and a column pass).
      cv::Mat guarded;
      cv::dilate(foreground_mask(frames[c], backgrounds_[c]), guarded, cv::getStructuringElement(cv::MORPH_RECT, {9, 9}));
      if (auto s = backgrounds_[c].adapt(frames[c], guarded); !s) return s.error();
    }
  }
  auto fused = fuse(blobs, *lut_, grid_, options_.fusion);
  if (!fused) return fused.error();
  FrameSetResult out;
  out.timestamp = timestamp;
  out.fusion = std::move(*fused);
  std::vector<Touch> weak;
  for (const Touch& t : out.fusion.rejected) {
    if (t.can_continue) weak.push_back(t);
  }
  SetCameras cameras{0, options_.fusion.min_cameras};
  for (size_t c = 0; c < frames.size() && c < 32; ++c) {
    if (!frames[c].empty()) cameras.present |= 1u << c;
  }
  out.events = tracker_.update(out.fusion.touches, timestamp, weak, cameras);
  out.active = tracker_.active();
  return out;
}

}  // namespace touchshell::sense
