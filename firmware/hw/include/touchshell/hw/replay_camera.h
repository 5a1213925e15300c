#pragma once
// Recorded camera frames on disk, and a camera that plays them back: how a field problem is
// brought to a desk (record on the box with `touchshell record`, replay with a board whose
// cameras have `"backend": "replay"`), and how sensing is tested on frames that did not come
// from the simulator.
//
// A recording of one camera is a folder: frames.csv ("sequence,timestamp_ns,file", one line a
// frame, in order) and the frames it names as 8-bit grey PNG files beside it.

#include <filesystem>
#include <mutex>
#include <fstream>
#include <string>
#include <vector>

#include "touchshell/devices/camera_source.h"
#include "touchshell/devices/clock.h"

namespace touchshell::hw {

struct RecordedFrame {
  uint64_t sequence = 0;
  Nanoseconds timestamp = 0;
  std::filesystem::path file;  // absolute: resolved against the recording's folder
};

// frames.csv's text as frames. Sequences and timestamps must increase; files stay inside the
// folder. Errors name the file and line. Pure.
Result<std::vector<RecordedFrame>> parse_frame_index(const std::string& text, const std::filesystem::path& folder);

// Writes one camera's frames into a folder (created; it must be empty or new).
class FrameRecorder {
 public:
  static Result<FrameRecorder> create(const std::filesystem::path& folder);
  Status write(const Frame& frame);
  size_t frames() const { return frames_; }

 private:
  explicit FrameRecorder(std::filesystem::path folder) : folder_(std::move(folder)) {}
  std::filesystem::path folder_;
  std::shared_ptr<std::ofstream> index_;
  size_t frames_ = 0;
};

// Where a recording's time lies on the clock, shared by the cameras of one recording: their
// frames then keep the times between them they were recorded with (sensing makes frame sets
// by capture time; cameras each starting their own time would be a start's length apart).
// The first camera to start while none plays fixes it; it is let go when the last stops.
class ReplayTimeline {
 public:
  // The clock time minus the recorded time, for a camera starting now whose recording starts
  // at `recorded_first`.
  Nanoseconds join(Nanoseconds now, Nanoseconds recorded_first);
  void leave();

 private:
  std::mutex mutex_;
  int playing_ = 0;
  Nanoseconds offset_ = 0;
};

struct ReplayCameraOptions {
  std::string name;
  std::filesystem::path folder;
  ImageSize size;  // the board's: a recording at another size is an error
  double fps = 60;
  bool loop = true;  // start again at the end (sensing relearns nothing: the times go on)
  std::shared_ptr<ReplayTimeline> timeline;  // shared by a recording's cameras; null: a time of its own
};

// Plays a recording at the pace it was recorded, with times on `clock` from start() on. A
// frame that will not load is an error for that frame; the next one plays.
class ReplayCamera final : public CameraSource {
 public:
  ReplayCamera(ReplayCameraOptions options, Clock& clock) : options_(std::move(options)), clock_(clock) {}
  const std::string& name() const override { return options_.name; }
  ImageSize size() const override { return options_.size; }
  double fps() const override { return options_.fps; }
  Status start() override;
  void stop() override;
  Result<Frame> next_frame() override;

 private:
  ReplayCameraOptions options_;
  Clock& clock_;
  std::vector<RecordedFrame> frames_;
  bool started_ = false;
  size_t next_ = 0;
  Nanoseconds offset_ = 0, loop_offset_ = 0;  // a frame's time: its recorded time plus both
  uint64_t sequence_offset_ = 0;
};

}  // namespace touchshell::hw
