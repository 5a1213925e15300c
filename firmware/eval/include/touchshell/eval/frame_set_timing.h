#pragma once
// How far apart in capture time the frames of a set are, for sim cameras with a given
// timing (board.h's SimCameraTiming, through the sim cameras' own clock), under the two ways
// of making sets: by capture time (sense/frame_pairing.h's FrameSetQueues, the pipeline's own) and by
// arrival (each camera's newest frame once every camera has one, what it did before). The
// cameras' frames are replayed in the order they arrive, to a reader that is busy for
// `processing` after taking each set, so that the times are exact and the run takes no
// longer than the arithmetic.

#include "touchshell/core/board.h"
#include "touchshell/sense/pipeline.h"

namespace touchshell::eval {

struct FrameSetTimingOptions {
  size_t cameras = 4;
  double fps = 60;
  bool triggered = false;                    // on one camera_trigger's pulses, else free running
  size_t sets = 600;                         // 10 s at 60 fps
  Nanoseconds processing = 2'000'000;        // the reader's time per set
  Nanoseconds tolerance = 8'333'333;         // half a frame at 60 fps, as the pipeline's
  uint64_t seed = 1;
};

struct FrameSetTiming {
  sense::LatencyStats by_capture_time, by_arrival;  // the sets' spreads, ms
  uint64_t frames_dropped_by_capture_time = 0;
  // Sets by capture time that a camera sat out, having no frame within the tolerance (its
  // phase is too far from the others'); by arrival, every set has every camera.
  uint64_t sets_missing_a_camera = 0;
};

FrameSetTiming measure_frame_set_timing(const SimCameraTiming& timing, const FrameSetTimingOptions& options);

}  // namespace touchshell::eval
