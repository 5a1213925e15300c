#pragma once
// The pure half of libcamera capture: which camera of the machine a board names, which
// stream to ask for, whether what libcamera granted after validation will do, the board's
// control profile as libcamera controls and back from a request's metadata, and when a frame
// was captured. Everything here speaks in plain values (the seam in libcamera_camera.h turns
// libcamera's objects into them), so that it is tested with constructed inputs.

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "touchshell/core/board.h"
#include "touchshell/core/result.h"
#include "touchshell/core/time.h"

namespace touchshell::hw {

// A pixel format a stream offers, by libcamera's name (PixelFormat::toString(): "R8",
// "R10_CSI2P", "YUV420"), with the frame sizes it offers in it.
struct LibcameraStreamOffer {
  std::string pixel_format;
  std::vector<ImageSize> sizes;
};

// A control a camera accepts, by libcamera's name, with its range.
struct LibcameraControlRange {
  std::string name;
  std::string min, max;  // as libcamera prints them
};

// What the machine's libcamera says about one camera.
struct LibcameraCameraInfo {
  std::string id;        // libcamera's camera id, stable across boots (the sensor's place on the bus)
  std::string model;     // properties::Model, e.g. "ov9281"
  std::string location;  // properties::Location: "front", "back", "external", or ""
  // The formats of the raw stream (the sensor's own, StreamRole::Raw) and of the processed
  // stream (the ISP's output, StreamRole::Viewfinder).
  std::vector<LibcameraStreamOffer> raw, processed;
  std::vector<LibcameraControlRange> controls;
  bool has_control(const std::string& name) const;
};

// The camera a board's `device` names: the camera id exactly; else a model ("ov9281") when
// the machine has one camera of that model, or the model with its place among the cameras of
// that model in id order ("ov9281#1": the second). The error names the board's camera and
// lists the cameras there are.
Result<LibcameraCameraInfo> find_libcamera_camera(const std::vector<LibcameraCameraInfo>& cameras, const std::string& device,
                                                  const std::string& camera_name);

enum class LibcameraRole { raw, processed };
const char* to_string(LibcameraRole role);

struct LibcameraStreamRequest {
  LibcameraRole role = LibcameraRole::processed;
  std::string pixel_format;
  ImageSize size;
  unsigned buffers = 4;
};

// The stream to ask for: the board's size exactly (the calibration was made at it) in the
// best grey it can come as. A mono sensor's raw stream comes first (no ISP between the sensor
// and the blob detector: 8-bit, then the deeper greys, then the MIPI-packed ones), then the
// processed stream's grey or the luma plane of a YUV format. The error lists what the camera
// offers.
Result<LibcameraStreamRequest> choose_libcamera_stream(const LibcameraCameraInfo& camera, ImageSize size, unsigned buffers,
                                                       const std::string& camera_name);

enum class LibcameraValidation { valid, adjusted, invalid };

// What libcamera granted after CameraConfiguration::validate() (and what configure() kept).
struct LibcameraStream {
  LibcameraValidation validation = LibcameraValidation::valid;
  std::string pixel_format;
  ImageSize size;
  unsigned stride = 0;  // bytes per line of the first plane
  unsigned buffers = 0;
};

// Whether a granted stream will do: invalid, another size than the board's, or a format this
// backend cannot turn into grey is an error that says what was asked and what was granted;
// an adjustment that keeps the size (another grey, more buffers, a padded stride) is fine,
// and the returned text says what was adjusted (empty when nothing was), for the log.
Result<std::string> accept_libcamera_stream(const LibcameraStreamRequest& asked, const LibcameraStream& granted,
                                            const std::string& camera_name);

// The V4L2 pixel format whose buffers are laid out as this libcamera format's first plane
// (to_grey in v4l2_format.h converts them), or 0 when there is none this backend converts.
// YUV formats give their luma plane as V4L2's GREY.
uint32_t libcamera_grey_fourcc(const std::string& pixel_format);

// Controls by libcamera's names (control_ids.h); nullopt: not sent.
struct LibcameraControlValues {
  std::optional<bool> ae_enable, awb_enable;
  std::optional<int32_t> exposure_time_us;
  std::optional<float> analogue_gain;
  std::optional<std::pair<int64_t, int64_t>> frame_duration_limits_us;
  bool empty() const;
};

// The board's profile as controls: auto exposure (and auto white balance, where the camera
// has it) off, the exposure in microseconds, the gain as libcamera's multiplier (1.0 is
// unity), and the frame duration held at the board's rate. `controls` null: only the rate.
// The error names the control the camera lacks.
Result<LibcameraControlValues> libcamera_controls_for(const CameraControls* controls, double fps,
                                                      const LibcameraCameraInfo& camera, const std::string& camera_name);

// What one completed request reports it captured with (its metadata); nullopt: not reported.
struct LibcameraMetadata {
  std::optional<int64_t> sensor_timestamp_ns;  // controls::SensorTimestamp: the start of exposure
  std::optional<int32_t> exposure_time_us;
  std::optional<float> analogue_gain;
  std::optional<int64_t> frame_duration_us;
};

// The controls a frame's metadata says the pipeline applied; nullopt when it reports no
// exposure. A gain it does not report is taken as the one asked.
std::optional<CameraControls> applied_controls(const LibcameraMetadata& metadata, const CameraControls& asked);

// Whether the applied controls are what was asked, up to the sensor's steps: exposure within
// 2 % or 20 us (a sensor sets it in whole lines), gain within 2 %.
bool controls_settled(const CameraControls& applied, const CameraControls& asked);

// When a frame was captured (mid-exposure, DESIGN.md §2), on the monotonic clock: the
// sensor's timestamp (the start of exposure) plus half the exposure the metadata reports (or
// half a frame when it reports none); without a sensor timestamp, the buffer's (the same
// clock, taken at the end of the frame) less half a frame; without either, the time the
// frame was taken from the queue less a frame.
Nanoseconds libcamera_capture_time(const LibcameraMetadata& metadata, uint64_t buffer_timestamp_ns, Nanoseconds frame_period,
                                   Nanoseconds completed_at);

// The frames missed between two of a camera's frame sequence numbers (a stream's sequence
// counts every frame the sensor made): 0 for consecutive frames.
uint64_t frames_missed(uint32_t previous, uint32_t next);

}  // namespace touchshell::hw
