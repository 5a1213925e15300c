// touchshell content landmarks: the face's landmarks found on a calibration's scanned
// surface (or, for a look at what the finder makes of a shell, on a sim board's true shell),
// as JSON and as a picture of the height map they were found on. With a sim board whose
// shell has known landmarks, each one's distance from the truth.
#include <fmt/format.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "commands.h"
#include "shell_truth.h"
#include "touchshell/calib/calibration_stage2.h"
#include "touchshell/core/board.h"
#include "touchshell/core/mesh_io.h"
#include "touchshell/render/content_fit.h"
#include "touchshell/render/face_landmarks.h"
#include "touchshell/sim/shells.h"

namespace touchshell::cli {
namespace {

struct LandmarkOptions {
  std::string calibration, board, out;
};

int fail(const std::string& message) {
  fmt::print(stderr, "{}\n", message);
  return kExitFailure;
}

// The height map shaded as if lit from the upper left, a 10 mm grid, and each landmark found
// as a dot with its name (green: confident, orange: less, by its confidence).
cv::Mat3b landmark_picture(const render::ScanLandmarks& found) {
  constexpr int kScale = 3;  // picture pixels a millimetre cell
  const cv::Mat1f& h = found.height;
  cv::Mat3b picture(h.rows, h.cols, cv::Vec3b(40, 30, 30));
  for (int r = 1; r + 1 < h.rows; ++r) {
    for (int c = 1; c + 1 < h.cols; ++c) {
      const float dx = (h(r, c + 1) - h(r, c - 1)) / 2, dy = (h(r - 1, c) - h(r + 1, c)) / 2;
      if (std::isnan(dx) || std::isnan(dy)) continue;
      const Eigen::Vector3f n = Eigen::Vector3f(-dx, -dy, static_cast<float>(found.cell_mm)).normalized();
      const float shade = std::clamp(n.dot(Eigen::Vector3f(-0.4f, 0.5f, 0.77f).normalized()), 0.0f, 1.0f);
      picture(r, c) = cv::Vec3b(cv::saturate_cast<uchar>(60 + 180 * shade), cv::saturate_cast<uchar>(70 + 175 * shade),
                                cv::saturate_cast<uchar>(80 + 175 * shade));
    }
  }
  cv::resize(picture, picture, {}, kScale, kScale, cv::INTER_LINEAR);
  // The patient's left is +x on the map; a picture seen from in front has it on the right.
  const auto to_px = [&](const Eigen::Vector3d& p) {
    const Eigen::Vector3d d = p - found.map_origin;
    const double x = d.dot(found.across), y = d.dot(found.up);
    return cv::Point(static_cast<int>(std::lround(kScale * (x - found.x0_mm) / found.cell_mm)),
                     static_cast<int>(std::lround(kScale * (found.y0_mm - y) / found.cell_mm)));
  };
  for (int c = 0; c < h.cols; c += static_cast<int>(std::lround(10 / found.cell_mm))) {
    cv::line(picture, {c * kScale, 0}, {c * kScale, picture.rows - 1}, cv::Scalar(90, 90, 90), 1);
  }
  for (int r = 0; r < h.rows; r += static_cast<int>(std::lround(10 / found.cell_mm))) {
    cv::line(picture, {0, r * kScale}, {picture.cols - 1, r * kScale}, cv::Scalar(90, 90, 90), 1);
  }
  for (size_t i = 0; i < render::kFaceLandmarkCount; ++i) {
    const render::FoundLandmark& l = found.points[i];
    if (!l.found) continue;
    const cv::Point at = to_px(l.position);
    const cv::Scalar colour = l.confidence >= 0.5 ? cv::Scalar(60, 200, 60) : cv::Scalar(0, 140, 255);
    cv::circle(picture, at, 5, colour, cv::FILLED, cv::LINE_AA);
    // The patient's right is on the picture's left: its names go left of their dots.
    const std::string name(render::face_landmark_names()[i]);
    const int width = cv::getTextSize(name, cv::FONT_HERSHEY_SIMPLEX, 0.4, 1, nullptr).width;
    const cv::Point text = name.ends_with("_right") ? at + cv::Point(-8 - width, 4) : at + cv::Point(8, 4);
    cv::putText(picture, name, text, cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(20, 20, 160), 1, cv::LINE_AA);
  }
  return picture;
}

nlohmann::json landmarks_json(const render::ScanLandmarks& found) {
  nlohmann::json points = nlohmann::json::object();
  for (size_t i = 0; i < render::kFaceLandmarkCount; ++i) {
    const render::FoundLandmark& l = found.points[i];
    const std::string name(render::face_landmark_names()[i]);
    if (!l.found) {
      points[name] = nullptr;
      continue;
    }
    points[name] = {{"position_mm", {l.position.x(), l.position.y(), l.position.z()}}, {"confidence", l.confidence}};
  }
  return {{"landmarks", points},
          {"midline_normal", {found.midline_normal.x(), found.midline_normal.y(), found.midline_normal.z()}},
          {"asymmetry_mm", found.asymmetry_mm}};
}

int content_landmarks(const LandmarkOptions& o) {
  if (o.calibration.empty() && o.board.empty()) return fail("content landmarks: give --calibration, --board, or both");
  std::optional<Board> board;
  if (!o.board.empty()) {
    auto loaded = load_board(o.board);
    if (!loaded) return fail(loaded.error().message);
    if (!loaded->sim) return fail(fmt::format("{}: content landmarks --board needs a sim board (its true shell)", o.board));
    board = std::move(*loaded);
  }
  TriangleMesh surface;
  render::FaceFrame frame;
  std::string measured_on;
  // Rig points to the frame the landmarks are found in: GFX3 for a calibration, the rig's
  // own for a board's shell.
  Rigid3d frame_from_rig;
  if (!o.calibration.empty()) {
    const std::filesystem::path dir(o.calibration);
    auto projector = calib::read_projector(dir / "calibration.json");
    if (!projector) return fail(projector.error().message + " (run touchshell calibrate first)");
    auto scanned = read_mesh(dir / "surface.ply");
    if (!scanned) return fail(scanned.error().message);
    surface = std::move(*scanned);
    frame = render::face_frame_from_projector(projector->projector_from_gfx3);
    measured_on = "the calibration's scanned surface (calibrated geometry)";
    if (board) {
      auto gfx3_from_rig = true_gfx3_from_rig(*board);
      if (!gfx3_from_rig) return fail(gfx3_from_rig.error().message);
      frame_from_rig = *gfx3_from_rig;
    }
  } else {
    auto shell = sim::make_shell(board->sim->shell);
    if (!shell) return fail(shell.error().message);
    surface = std::move(*shell);
    frame.forward = Eigen::Vector3d::UnitZ(), frame.up = Eigen::Vector3d::UnitY();
    measured_on = "the sim board's true shell, seen square on (true geometry)";
  }
  auto found = render::find_face_landmarks(surface, frame);
  if (!found) return fail(found.error().message);
  nlohmann::json out = landmarks_json(*found);
  out["measured_on"] = measured_on;
  if (board) {
    out["landmarks_against_the_shell"] = landmarks_against_the_shell(*board, frame_from_rig, [&](const std::string& name) {
      const auto which = render::face_landmark_from_name(name);
      return which && (*found)[*which].found ? std::optional<Eigen::Vector3d>((*found)[*which].position) : std::nullopt;
    });
  }
  if (!o.out.empty()) {
    if (!cv::imwrite(o.out, landmark_picture(*found))) return fail(fmt::format("{}: could not write the picture", o.out));
    out["picture"] = o.out;
    // What a point on the picture is: its grid is 10 mm, its top-left cell at `top_left_mm`,
    // each picture pixel a third of a millimetre along `right` and `down`.
    const Eigen::Vector3d top_left = found->map_origin + found->x0_mm * found->across + found->y0_mm * found->up;
    out["picture_frame"] = {{"top_left_mm", {top_left.x(), top_left.y(), top_left.z()}},
                            {"right", {found->across.x(), found->across.y(), found->across.z()}},
                            {"down", {-found->up.x(), -found->up.y(), -found->up.z()}},
                            {"pixels_per_mm", 3.0 / found->cell_mm}};
  }
  fmt::print("{}\n", out.dump(2));
  return kExitOk;
}

}  // namespace

void add_landmark_commands(CLI::App& app, int& result) {
  CLI::App* content = app.get_subcommand("content");  // made by add_render_commands
  auto o = std::make_shared<LandmarkOptions>();
  CLI::App* landmarks = content->add_subcommand(
      "landmarks", "The face's landmarks found on a calibration's scanned surface, as JSON, with a picture of where (--out); "
                   "with a sim board, their distance from the shell's true ones");
  landmarks->add_option("--calibration", o->calibration, "the calibration folder (calibration.json, surface.ply)");
  landmarks->add_option("--board", o->board, "a sim board: its true landmarks to compare with, or without --calibration its true shell to search");
  landmarks->add_option("--out", o->out, "a picture (.png) of the height map with the landmarks found");
  landmarks->callback([o, &result] { result = content_landmarks(*o); });
}

}  // namespace touchshell::cli
