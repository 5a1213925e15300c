#include "touchshell/hw/replay_camera.h"

#include <fmt/format.h>

#include <charconv>
#include <sstream>
#include <system_error>

#include <opencv2/imgcodecs.hpp>

namespace touchshell::hw {
namespace {

constexpr const char* kHeader = "sequence,timestamp_ns,file";

template <class T>
bool parse_number(std::string_view text, T& out) {
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), out);
  return error == std::errc() && end == text.data() + text.size();
}

}  // namespace

Result<std::vector<RecordedFrame>> parse_frame_index(const std::string& text, const std::filesystem::path& folder) {
  const std::string where = (folder / "frames.csv").string();
  std::vector<RecordedFrame> frames;
  std::istringstream lines(text);
  std::string line;
  int number = 0;
  while (std::getline(lines, line)) {
    ++number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (number == 1) {
      if (line != kHeader) return make_error(fmt::format("{}:1: expected the header '{}', got '{}'", where, kHeader, line));
      continue;
    }
    if (line.empty()) continue;
    const auto first = line.find(','), second = line.find(',', first == std::string::npos ? 0 : first + 1);
    if (first == std::string::npos || second == std::string::npos) {
      return make_error(fmt::format("{}:{}: expected sequence,timestamp_ns,file", where, number));
    }
    RecordedFrame f;
    const std::string_view view(line);
    if (!parse_number(view.substr(0, first), f.sequence)) return make_error(fmt::format("{}:{}: the sequence is not a whole number", where, number));
    if (!parse_number(view.substr(first + 1, second - first - 1), f.timestamp)) {
      return make_error(fmt::format("{}:{}: the timestamp is not a whole number of nanoseconds", where, number));
    }
    const std::filesystem::path file(line.substr(second + 1));
    if (file.empty() || file.is_absolute() || file.lexically_normal().string().starts_with("..")) {
      return make_error(fmt::format("{}:{}: the file must be a name inside the recording's folder, got '{}'", where, number, file.string()));
    }
    f.file = folder / file;
    if (!frames.empty() && (f.sequence <= frames.back().sequence || f.timestamp <= frames.back().timestamp)) {
      return make_error(fmt::format("{}:{}: sequences and timestamps must increase", where, number));
    }
    frames.push_back(std::move(f));
  }
  if (number == 0) return make_error(where + ": empty");
  if (frames.empty()) return make_error(where + ": no frames");
  return frames;
}

Result<FrameRecorder> FrameRecorder::create(const std::filesystem::path& folder) {
  std::error_code ec;
  if (std::filesystem::exists(folder, ec) && !std::filesystem::is_empty(folder, ec)) {
    return make_error(fmt::format("{}: exists and is not empty; a recording goes into a new folder", folder.string()));
  }
  std::filesystem::create_directories(folder, ec);
  if (ec) return make_error(fmt::format("{}: cannot create: {}", folder.string(), ec.message()));
  FrameRecorder recorder(folder);
  recorder.index_ = std::make_shared<std::ofstream>(folder / "frames.csv");
  if (!*recorder.index_) return make_error(fmt::format("{}: cannot write", (folder / "frames.csv").string()));
  *recorder.index_ << kHeader << '\n';
  return recorder;
}

Status FrameRecorder::write(const Frame& frame) {
  if (frame.image.type() != CV_8UC1) return make_error("recording: frames must be 8-bit grey");
  const std::string name = fmt::format("frame_{:06d}.png", frames_);
  // The PNG first, then its line: an interrupted recording never names a missing file.
  if (!cv::imwrite((folder_ / name).string(), frame.image)) {
    return make_error(fmt::format("{}: cannot write", (folder_ / name).string()));
  }
  *index_ << frame.sequence << ',' << frame.timestamp << ',' << name << '\n';
  index_->flush();
  if (!*index_) return make_error(fmt::format("{}: cannot write", (folder_ / "frames.csv").string()));
  ++frames_;
  return {};
}

Nanoseconds ReplayTimeline::join(Nanoseconds now, Nanoseconds recorded_first) {
  std::lock_guard lock(mutex_);
  if (playing_++ == 0) offset_ = now - recorded_first;
  return offset_;
}

void ReplayTimeline::leave() {
  std::lock_guard lock(mutex_);
  if (playing_ > 0) --playing_;
}

Status ReplayCamera::start() {
  if (started_) return {};
  const auto index = options_.folder / "frames.csv";
  std::ifstream in(index);
  if (!in) return make_error(fmt::format("camera {}: {}: cannot read (is it a recording made by `touchshell record`?)", options_.name, index.string()));
  std::stringstream text;
  text << in.rdbuf();
  auto frames = parse_frame_index(text.str(), options_.folder);
  if (!frames) return make_error(fmt::format("camera {}: {}", options_.name, frames.error().message));
  // The size is checked on the first frame now, so that a wrong recording fails at start.
  const cv::Mat first = cv::imread(frames->front().file.string(), cv::IMREAD_GRAYSCALE);
  if (first.empty()) return make_error(fmt::format("camera {}: {}: cannot read the image", options_.name, frames->front().file.string()));
  if (first.cols != options_.size.width || first.rows != options_.size.height) {
    return make_error(fmt::format("camera {}: the recording is {}x{}, the board says {}x{}", options_.name, first.cols, first.rows,
                                  options_.size.width, options_.size.height));
  }
  frames_ = std::move(*frames);
  next_ = 0;
  loop_offset_ = 0;
  sequence_offset_ = 0;
  const Nanoseconds now = clock_.now();
  offset_ = options_.timeline ? options_.timeline->join(now, frames_.front().timestamp) : now - frames_.front().timestamp;
  started_ = true;
  return {};
}

void ReplayCamera::stop() {
  if (started_ && options_.timeline) options_.timeline->leave();
  started_ = false;
}

Result<Frame> ReplayCamera::next_frame() {
  if (!started_) return make_error(fmt::format("camera {}: next_frame before start", options_.name));
  if (next_ == frames_.size()) {
    if (!options_.loop) return make_error(fmt::format("camera {}: the recording has ended", options_.name));
    // The next round starts a frame after this one ended, so that time and sequence go on.
    const Nanoseconds period = period_of(options_.fps);
    loop_offset_ += frames_.back().timestamp - frames_.front().timestamp + period;
    sequence_offset_ += frames_.back().sequence - frames_.front().sequence + 1;
    next_ = 0;
  }
  const RecordedFrame& recorded = frames_[next_++];
  Frame frame;
  frame.timestamp = offset_ + loop_offset_ + recorded.timestamp;
  frame.sequence = sequence_offset_ + (recorded.sequence - frames_.front().sequence);
  clock_.sleep_until(frame.timestamp);
  frame.image = cv::imread(recorded.file.string(), cv::IMREAD_GRAYSCALE);
  if (frame.image.empty()) return make_error(fmt::format("camera {}: {}: cannot read the image", options_.name, recorded.file.string()));
  if (frame.image.cols != options_.size.width || frame.image.rows != options_.size.height) {
    return make_error(fmt::format("camera {}: {} is {}x{}, the board says {}x{}", options_.name, recorded.file.string(),
                                  frame.image.cols, frame.image.rows, options_.size.width, options_.size.height));
  }
  return frame;
}

}  // namespace touchshell::hw
