#pragma once
// The capture sequencer of the structured-light scan: visible mode over GPIO, each pattern
// shown until the cameras really see it, frames averaged, GPIO restored however it ends.

#include <map>
#include <span>
#include <string>
#include <vector>

#include "touchshell/calib/camera_capture.h"
#include "touchshell/calib/patterns.h"
#include "touchshell/devices/gpio_line.h"
#include "touchshell/devices/projector_output.h"

namespace touchshell::calib {

struct ScanCaptureOptions {
  int frames_per_pattern = 2;   // averaged, against noise
  int max_latency_frames = 12;  // a display slower than this is an error
  // The latency is the number of frames until camera 0's mean brightness rises by this many
  // DN after the projector goes from black to white.
  double change_dn = 8;
  // The board's cameras: their scan profile is locked before the latency is measured (so
  // before the first pattern), the sensing one set back at the end, also on failure. Empty:
  // the cameras are left as they are.
  std::vector<CameraConfig> profiles;
  Status check() const;
};

struct ScanCapture {
  int latency_frames = 0;  // measured: frames from show() until the cameras see the change
  int frames_per_pattern = 1;  // frames averaged into each image
  // images[pattern name][camera] : CV_8UC1
  std::map<std::string, std::vector<cv::Mat>> images;
  // timestamps[pattern name][camera]: the capture time of the first frame averaged, on the
  // cameras' clock (for a capture sent in from the field: were the frames in step?)
  std::map<std::string, std::vector<Nanoseconds>> timestamps;
};

// The cameras must be started. Switches every IR-pass filter out and every IR light off
// (ir_filter_N / ir_illuminator_N roles), and puts every line back as it was at the end,
// also on failure. Progress: one step per pattern.
Result<ScanCapture> capture_patterns(std::span<CameraSource* const> cameras, ProjectorOutput& projector,
                                     std::span<GpioLine* const> lines, const std::vector<Pattern>& patterns,
                                     const ScanCaptureOptions& options, const ProgressFn& progress);

}  // namespace touchshell::calib
