#include "touchshell/hw/libcamera_stream.h"

#include <fmt/format.h>
#include <linux/videodev2.h>

#include <algorithm>
#include <cmath>
#include <map>

namespace touchshell::hw {
namespace {

// V4L2 has Y12P (MIPI-packed 12-bit grey) from Linux 5.x on; older headers lack the name.
constexpr uint32_t kY12P = v4l2_fourcc('Y', '1', '2', 'P');

// The raw stream's greys, best first: 8-bit costs no conversion, the deeper ones keep the
// sensor's depth until the shift, the MIPI-packed ones are what a CSI receiver writes.
constexpr const char* kRawGreys[] = {"R8", "R16", "R12", "R10", "R12_CSI2P", "R10_CSI2P"};
// The processed stream's: grey, then a YUV format's luma plane (planar first: its Y plane is
// contiguous), then the packed YUVs' every other byte.
constexpr const char* kProcessedGreys[] = {"R8", "YUV420", "YVU420", "NV12", "NV21", "NV16", "NV61", "YUV422", "YUYV", "UYVY"};

std::string describe_offers(const LibcameraCameraInfo& camera) {
  std::string out;
  const auto list = [&](const char* role, const std::vector<LibcameraStreamOffer>& offers) {
    for (const auto& o : offers) {
      if (!out.empty()) out += ", ";
      out += fmt::format("{} {}", role, o.pixel_format);
      for (const auto& s : o.sizes) out += fmt::format(" {}x{}", s.width, s.height);
    }
  };
  list("raw", camera.raw);
  list("processed", camera.processed);
  return out.empty() ? "nothing" : out;
}

std::string describe_cameras(const std::vector<LibcameraCameraInfo>& cameras) {
  if (cameras.empty()) return "libcamera finds no cameras on this machine";
  std::string out = "libcamera has";
  for (const auto& c : cameras) out += fmt::format(" '{}' ({}{}{})", c.id, c.model, c.location.empty() ? "" : ", ", c.location);
  return out;
}

bool offers(const std::vector<LibcameraStreamOffer>& offered, const std::string& format, ImageSize size) {
  return std::any_of(offered.begin(), offered.end(), [&](const LibcameraStreamOffer& o) {
    return o.pixel_format == format && std::find(o.sizes.begin(), o.sizes.end(), size) != o.sizes.end();
  });
}

bool near(double a, double b, double relative, double absolute) { return std::abs(a - b) <= std::max(absolute, relative * std::abs(b)); }

}  // namespace

bool LibcameraCameraInfo::has_control(const std::string& name) const {
  return std::any_of(controls.begin(), controls.end(), [&](const LibcameraControlRange& c) { return c.name == name; });
}

Result<LibcameraCameraInfo> find_libcamera_camera(const std::vector<LibcameraCameraInfo>& cameras, const std::string& device,
                                                  const std::string& camera_name) {
  for (const auto& c : cameras) {
    if (c.id == device) return c;
  }
  std::string model = device;
  std::optional<size_t> place;
  if (const auto hash = device.rfind('#'); hash != std::string::npos) {
    model = device.substr(0, hash);
    const std::string number = device.substr(hash + 1);
    if (number.empty() || !std::all_of(number.begin(), number.end(), [](char ch) { return ch >= '0' && ch <= '9'; })) {
      return make_error(fmt::format("camera {}: '{}': after '#' comes the camera's place among those of its model (0, 1, ...)",
                                    camera_name, device));
    }
    place = static_cast<size_t>(std::stoul(number));
  }
  std::vector<const LibcameraCameraInfo*> of_model;
  for (const auto& c : cameras) {
    if (c.model == model) of_model.push_back(&c);
  }
  std::sort(of_model.begin(), of_model.end(), [](const auto* a, const auto* b) { return a->id < b->id; });
  if (of_model.empty()) {
    return make_error(fmt::format("camera {}: no libcamera camera '{}' (an id, a model, or a model#N); {}", camera_name, device,
                                  describe_cameras(cameras)));
  }
  if (!place) {
    if (of_model.size() > 1) {
      return make_error(fmt::format("camera {}: {} cameras are '{}': name one by its id, or as {}#0 to {}#{} in id order; {}",
                                    camera_name, of_model.size(), model, model, model, of_model.size() - 1,
                                    describe_cameras(cameras)));
    }
    return *of_model.front();
  }
  if (*place >= of_model.size()) {
    return make_error(fmt::format("camera {}: '{}' asks for camera {} of model '{}', and there {} {}; {}", camera_name, device,
                                  *place, model, of_model.size() == 1 ? "is" : "are", of_model.size(),
                                  describe_cameras(cameras)));
  }
  return *of_model[*place];
}

const char* to_string(LibcameraRole role) { return role == LibcameraRole::raw ? "raw" : "processed"; }

Result<LibcameraStreamRequest> choose_libcamera_stream(const LibcameraCameraInfo& camera, ImageSize size, unsigned buffers,
                                                       const std::string& camera_name) {
  for (const char* format : kRawGreys) {
    if (offers(camera.raw, format, size)) return LibcameraStreamRequest{LibcameraRole::raw, format, size, buffers};
  }
  for (const char* format : kProcessedGreys) {
    if (offers(camera.processed, format, size)) return LibcameraStreamRequest{LibcameraRole::processed, format, size, buffers};
  }
  return make_error(fmt::format("camera {} ('{}'): offers no grey or YUV stream at the board's {}x{}; it offers {}", camera_name,
                                camera.id, size.width, size.height, describe_offers(camera)));
}

Result<std::string> accept_libcamera_stream(const LibcameraStreamRequest& asked, const LibcameraStream& granted,
                                            const std::string& camera_name) {
  const std::string what = fmt::format("{} {} {}x{}", to_string(asked.role), asked.pixel_format, asked.size.width, asked.size.height);
  if (granted.validation == LibcameraValidation::invalid) {
    return make_error(fmt::format("camera {}: libcamera refuses the stream {}", camera_name, what));
  }
  if (granted.size != asked.size) {
    return make_error(fmt::format("camera {}: asked for {}, libcamera adjusted it to {} {}x{}; the board's size must be the "
                                  "sensor's own (the calibration is made at it)",
                                  camera_name, what, granted.pixel_format, granted.size.width, granted.size.height));
  }
  if (libcamera_grey_fourcc(granted.pixel_format) == 0) {
    return make_error(fmt::format("camera {}: asked for {}, libcamera adjusted it to {}, which this backend cannot read as grey",
                                  camera_name, what, granted.pixel_format));
  }
  if (granted.buffers == 0) return make_error(fmt::format("camera {}: libcamera gives the stream {} no buffers", camera_name, what));
  std::vector<std::string> changes;
  if (granted.pixel_format != asked.pixel_format) changes.push_back(fmt::format("format {} for {}", granted.pixel_format, asked.pixel_format));
  if (granted.buffers != asked.buffers) changes.push_back(fmt::format("{} buffers for {}", granted.buffers, asked.buffers));
  if (granted.validation == LibcameraValidation::adjusted && changes.empty()) changes.push_back("the stride or colour space");
  std::string text;
  for (const auto& c : changes) text += (text.empty() ? "" : ", ") + c;
  return text;
}

uint32_t libcamera_grey_fourcc(const std::string& pixel_format) {
  static const std::map<std::string, uint32_t> kLayouts = {
      {"R8", V4L2_PIX_FMT_GREY},      {"R10", V4L2_PIX_FMT_Y10},     {"R12", V4L2_PIX_FMT_Y12},     {"R16", V4L2_PIX_FMT_Y16},
      {"R10_CSI2P", V4L2_PIX_FMT_Y10P}, {"R12_CSI2P", kY12P},       {"YUYV", V4L2_PIX_FMT_YUYV},   {"UYVY", V4L2_PIX_FMT_UYVY},
      // The planar and semi-planar YUVs start with a full-size 8-bit luma plane.
      {"YUV420", V4L2_PIX_FMT_GREY}, {"YVU420", V4L2_PIX_FMT_GREY}, {"NV12", V4L2_PIX_FMT_GREY},  {"NV21", V4L2_PIX_FMT_GREY},
      {"NV16", V4L2_PIX_FMT_GREY},   {"NV61", V4L2_PIX_FMT_GREY},   {"YUV422", V4L2_PIX_FMT_GREY}};
  const auto it = kLayouts.find(pixel_format);
  return it == kLayouts.end() ? 0 : it->second;
}

bool LibcameraControlValues::empty() const {
  return !ae_enable && !awb_enable && !exposure_time_us && !analogue_gain && !frame_duration_limits_us;
}

Result<LibcameraControlValues> libcamera_controls_for(const CameraControls* controls, double fps,
                                                      const LibcameraCameraInfo& camera, const std::string& camera_name) {
  LibcameraControlValues values;
  if (fps > 0 && camera.has_control("FrameDurationLimits")) {
    const auto period_us = static_cast<int64_t>(std::llround(1e6 / fps));
    values.frame_duration_limits_us = std::pair{period_us, period_us};
  }
  if (!controls) return values;
  if (!camera.has_control("ExposureTime")) {
    return make_error(fmt::format("camera {} ('{}'): has no ExposureTime control, so its exposure cannot be fixed; "
                                  "'touchshell cameras list' shows the controls it has",
                                  camera_name, camera.id));
  }
  if (camera.has_control("AeEnable")) values.ae_enable = false;
  if (camera.has_control("AwbEnable")) values.awb_enable = false;
  values.exposure_time_us = static_cast<int32_t>(std::lround(controls->exposure_us));
  if (controls->gain) {
    if (!camera.has_control("AnalogueGain")) {
      return make_error(fmt::format("camera {} ('{}'): has no AnalogueGain control; remove 'gain' from its controls in the board",
                                    camera_name, camera.id));
    }
    if (*controls->gain <= 0) {
      return make_error(fmt::format("camera {}: gain {:g}: a libcamera gain is a multiplier (1 is unity), above 0", camera_name,
                                    *controls->gain));
    }
    values.analogue_gain = static_cast<float>(*controls->gain);
  }
  return values;
}

std::optional<CameraControls> applied_controls(const LibcameraMetadata& metadata, const CameraControls& asked) {
  if (!metadata.exposure_time_us) return std::nullopt;
  CameraControls applied;
  applied.exposure_us = *metadata.exposure_time_us;
  applied.gain = metadata.analogue_gain ? std::optional<double>(*metadata.analogue_gain) : asked.gain;
  return applied;
}

bool controls_settled(const CameraControls& applied, const CameraControls& asked) {
  if (!near(applied.exposure_us, asked.exposure_us, 0.02, 20)) return false;
  if (asked.gain && (!applied.gain || !near(*applied.gain, *asked.gain, 0.02, 0))) return false;
  return true;
}

Nanoseconds libcamera_capture_time(const LibcameraMetadata& metadata, uint64_t buffer_timestamp_ns, Nanoseconds frame_period,
                                   Nanoseconds completed_at) {
  if (metadata.sensor_timestamp_ns && *metadata.sensor_timestamp_ns > 0) {
    const Nanoseconds half_exposure = metadata.exposure_time_us ? Nanoseconds{*metadata.exposure_time_us} * 500 : frame_period / 2;
    return *metadata.sensor_timestamp_ns + half_exposure;
  }
  if (buffer_timestamp_ns > 0) return static_cast<Nanoseconds>(buffer_timestamp_ns) - frame_period / 2;
  return completed_at - frame_period;
}

uint64_t frames_missed(uint32_t previous, uint32_t next) {
  // Unsigned arithmetic: a sequence that wraps past 2^32 still counts right.
  const uint32_t step = next - previous;
  return step == 0 ? 0 : step - 1;
}

}  // namespace touchshell::hw
