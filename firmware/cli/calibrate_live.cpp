// touchshell calibrate cameras --live: the guided camera calibration, with someone moving a
// printed checkerboard in front of the cameras (on a sim board, its scripted person).
#include <fmt/format.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <thread>

#include "board_devices.h"
#include "calibrate_stages.h"
#include "touchshell/calib/live_capture.h"
#include "touchshell/core/atomic_file.h"

namespace touchshell::cli {
namespace {

// How far the capture has come, for the progress line: each camera's share of its views,
// image cells, tilt and distance ranges; 100 only when every gate passed.
double percent_done(const calib::GuidedCapture& capture, const calib::GuidedCaptureOptions& o) {
  double sum = 0;
  for (const auto& p : capture.progress()) {
    const auto share = [](double have, double need) { return need <= 0 ? 1.0 : std::min(1.0, have / need); };
    sum += (share(p.views, o.min_views) + share(p.cells, o.min_cells) + share(p.tilt_bins, o.min_tilt_bins) +
            share(p.size_bins, o.min_size_bins)) / 4;
  }
  const double all = 100 * sum / static_cast<double>(std::max<size_t>(1, capture.progress().size()));
  return capture.not_done().empty() ? 100.0 : std::min(99.0, all);
}

Status write_picture(const std::filesystem::path& file, const cv::Mat& image) {
  std::vector<uint8_t> bytes;
  const std::string ext = file.extension().string();
  // JPEG at 80: the panel fetches it every second, and camera noise makes it large.
  const std::vector<int> params = {cv::IMWRITE_JPEG_QUALITY, 80};
  if (!cv::imencode(ext.empty() ? std::string(".png") : ext, image, bytes, params)) {
    return make_error(fmt::format("{}: cannot encode a picture as {}", file.string(), ext));
  }
  return write_file_atomically(file, std::string(bytes.begin(), bytes.end()));
}

}  // namespace

Result<std::vector<calib::CameraObservations>> capture_cameras_live(const Board& board, const CameraOptions& o, CheckerboardSpec& spec,
                                                                    nlohmann::json& report) {
  SteppedClock sim_clock;  // a sim board's; real devices keep their own steady clock
  auto devices = open_board_devices(board, sim_clock, ProjectorUse::none);
  if (!devices) return devices.error();
  CheckerboardJig* jig = devices->devices->calibration_jig();
  if (jig != nullptr && o.squares.empty()) spec = jig->spec();  // a bench jig holds its own board
  if (spec.squares_x == 0) {
    return make_error(fmt::format("calibrate cameras --live: board {} does not say which board you hold: give --squares X,Y "
                                  "--square-mm S (and --pattern charuco --marker-mm M for a ChArUco board), or add "
                                  "calibration_target to the board file (board/README.md)",
                                  board.name));
  }
  // A bench jig is handed to its person; on a real bench the person is simply there.
  if (jig != nullptr) {
    if (auto s = jig->start_moving(); !s) return s.error();
  }
  const std::vector<CameraSource*> sources = devices->devices->camera_sources();
  if (auto s = start_cameras(sources); !s) return s.error();

  calib::LiveCaptureOptions options;
  options.profiles = board.cameras;  // the checkerboard's exposure during, the sensing one after
  options.timeout = static_cast<Nanoseconds>(o.live_timeout_s * kNanosecondsPerSecond);
  const std::filesystem::path out(o.out);
  std::error_code ec;
  std::filesystem::create_directories(out / "pictures", ec);
  const auto start = std::chrono::steady_clock::now();
  Status picture_error;
  auto live = calib::capture_live(
      sources, devices->devices->clock(), spec, options,
      [&](const calib::LiveFrameSet& set, const calib::GuidedCapture& capture) {
        const double percent = percent_done(capture, options.guide);
        if (set.decision.kept) {
          std::string counts;
          for (const auto& p : capture.progress()) {
            counts += fmt::format(" {} {}{}", p.name, p.views, p.rms_px < 0 ? std::string() : fmt::format(" ({:.2f} px)", p.rms_px));
          }
          fmt::print(stderr, "\r[{:5.1f} s] {:3.0f}% view {} {};{}\n", seconds_since(start), percent, capture.views().size(),
                     set.decision.why, counts);
        } else {
          // The count too: a panel that polls now and then still sees the views come in.
          const std::string line = fmt::format("{} ({} views kept)", set.decision.why, capture.views().size());
          fmt::print(stderr, "\r[{:5.1f} s] {:3.0f}% {:<80}", seconds_since(start), percent, line);
        }
        if (!o.live_view.empty() && picture_error) picture_error = write_picture(o.live_view, calib::draw_live_view(set, capture, options.guide));
        if ((set.decision.kept || capture.not_done().empty()) && picture_error) {
          // Half size: it stays with the calibration, and noise makes a PNG of it large.
          cv::Mat half;
          cv::resize(calib::draw_live_view(set, capture, options.guide), half, cv::Size(), 0.5, 0.5, cv::INTER_AREA);
          picture_error = write_picture(out / "pictures" / "live_view.png", half);
        }
      });
  fmt::print(stderr, "\n");
  for (CameraSource* c : sources) c->stop();
  if (jig != nullptr) (void)jig->remove();
  if (!live) return live.error();
  if (!picture_error) return picture_error.error();
  // A jig puts the shell back itself; a person needs a moment, told on the terminal (and in
  // the panel, which shows these lines).
  if (jig == nullptr && live->not_done.empty()) {
    for (int left = static_cast<int>(std::ceil(o.shell_back_s)); left > 0; --left) {
      fmt::print(stderr, "\r[{:5.1f} s] 100% cameras done: put the shell back on and keep hands off; the scan starts in {} s\n",
                 seconds_since(start), left);
      std::this_thread::sleep_for(std::chrono::seconds(1));
    }
  }

  nlohmann::json views = nlohmann::json::array();
  for (Nanoseconds t : live->view_times) views.push_back(static_cast<double>(t) / kNanosecondsPerSecond);
  report["live"] = {{"frame_sets", live->frame_sets}, {"view_times_s", views}, {"not_done", live->not_done}};
  if (!live->not_done.empty()) {
    std::string why;
    for (const auto& r : live->not_done) why += "\n  " + r;
    return make_error(fmt::format("calibrate cameras --live: not done after {:.0f} s of the cameras' time:{}", o.live_timeout_s, why));
  }
  return live->observations;
}

}  // namespace touchshell::cli
