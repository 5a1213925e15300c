// The guided camera calibration, live, on the simulated bench's scripted person: views kept
// only while the board is held still, a board cut by the image edge never taken for a whole
// one, and the cameras it gives held to the bounds of camera calibration; then the command a
// technician runs.
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <nlohmann/json.hpp>

#include <fstream>

#include <opencv2/imgcodecs.hpp>

#include "test_support.h"
#include "touchshell/calib/camera_files.h"
#include "touchshell/calib/live_capture.h"
#include "touchshell/eval/calibration_eval.h"
#include "touchshell/sim/rig.h"

namespace touchshell {
namespace {

using nlohmann::json;
using testing::run_program;

// How many of the board's inner corners camera `c` sees (in its image, in front of it) with
// the board at rig_from_board: the truth, to know where the board was cut by an edge.
size_t corners_in_image(const sim::Truth& truth, size_t c, const Rigid3d& rig_from_board) {
  size_t in = 0;
  const sim::CameraTruth& cam = truth.cameras()[c];
  for (const auto& p : truth.jig().corners_board()) {
    const Eigen::Vector3d in_camera = cam.camera_from_rig * (rig_from_board * p);
    auto pixel = cam.model.project(in_camera);
    if (in_camera.z() > 0 && pixel && cam.model.contains(*pixel)) ++in;
  }
  return in;
}

// The cameras calibrated from the kept views, against the truth, within these bounds (each
// camera's worst).
struct CameraBounds {
  double focal_pct, principal_point_px, rotation_deg, translation_mm;
};

void expect_cameras_within(const calib::LiveCaptureResult& result, const CheckerboardSpec& spec, const sim::Truth& truth,
                           const CameraBounds& bounds) {
  auto calibration = calib::calibrate_cameras(result.observations, spec, {});
  ASSERT_TRUE(calibration) << calibration.error().message;
  for (const auto& f : calibration->failures) ADD_FAILURE() << f;
  std::vector<calib::CameraFileEntry> entries;
  for (const auto& c : calibration->cameras) entries.push_back({c.name, c.model, c.camera_from_gfx3});
  auto errors = eval::camera_errors(entries, truth);
  ASSERT_TRUE(errors) << errors.error().message;
  for (const auto& e : *errors) {
    SCOPED_TRACE(e.name);
    std::printf("%s: focal %.3f %%, principal point %.2f px, rotation %.4f deg, translation %.3f mm\n", e.name.c_str(),
                e.focal_error_pct, e.principal_point_error_px, e.rotation_error_deg, e.translation_error_mm);
    EXPECT_LE(e.focal_error_pct, bounds.focal_pct);
    EXPECT_LE(e.principal_point_error_px, bounds.principal_point_px);
    EXPECT_LE(e.rotation_error_deg, bounds.rotation_deg);
    EXPECT_LE(e.translation_error_mm, bounds.translation_mm);
  }
}

// Every view was kept while the scripted person held the board still.
void expect_kept_only_while_held(const calib::LiveCaptureResult& result, const sim::Truth& truth) {
  for (Nanoseconds t : result.view_times) {
    const auto state = truth.jig_script_at(t);
    ASSERT_TRUE(state);
    EXPECT_TRUE(state->held) << "a view kept while the board moved, at " << t * 1e-9 << " s";
  }
}

// The sim bench with its jig handed to the scripted person and the cameras started.
struct ScriptedBench {
  SteppedClock clock;
  std::unique_ptr<sim::Rig> rig;
  std::vector<CameraSource*> cameras;
};

void start_bench(const Board& board, ScriptedBench& bench) {
  auto rig = sim::Rig::create(board, bench.clock);
  ASSERT_TRUE(rig) << rig.error().message;
  bench.rig = std::move(*rig);
  ASSERT_TRUE(bench.rig->checkerboard_jig().start_moving());
  bench.cameras = bench.rig->camera_sources();
  ASSERT_TRUE(start_cameras(bench.cameras));
}

TEST(LiveCalibration, OnTheScriptedPersonItKeepsOnlyStillViewsAndMeetsTheCameraBounds) {
  auto board = load_board(testing::source_dir() / "board/sim");
  ASSERT_TRUE(board) << board.error().message;
  ScriptedBench bench;
  ASSERT_NO_FATAL_FAILURE(start_bench(*board, bench));
  const sim::Truth& truth = bench.rig->truth();
  CheckerboardJig& jig = bench.rig->checkerboard_jig();
  const std::vector<CameraSource*>& cameras = bench.cameras;

  calib::LiveCaptureOptions options;
  options.profiles = board->cameras;
  // Every frame set, against the truth: when a camera's corners are reported, the whole board
  // is in its image and they are where it is; cut boards are counted.
  int cut_by_an_edge = 0, sightings = 0, moving_sets = 0;
  double worst_corner_px = 0;
  auto result = calib::capture_live(cameras, bench.rig->clock(), jig.spec(), options,
                                    [&](const calib::LiveFrameSet& set, const calib::GuidedCapture&) {
                                      const auto state = truth.jig_script_at(set.t);
                                      ASSERT_TRUE(state);
                                      moving_sets += !state->held;
                                      const size_t all = truth.jig().corners_board().size();
                                      for (size_t c = 0; c < cameras.size(); ++c) {
                                        const size_t in = corners_in_image(truth, c, state->rig_from_board);
                                        if (in > 0 && in < all) ++cut_by_an_edge;
                                        if (!set.sightings[c]) continue;
                                        ++sightings;
                                        EXPECT_EQ(in, all) << "a board cut by the edge taken for a whole one, camera " << c;
                                        const sim::CameraTruth& cam = truth.cameras()[c];
                                        const auto corners = truth.jig().corners_board();
                                        for (size_t k = 0; k < corners.size(); ++k) {
                                          auto p = cam.model.project(cam.camera_from_rig * (state->rig_from_board * corners[k]));
                                          if (!p) continue;
                                          const cv::Point2f seen = (*set.sightings[c])[k];
                                          worst_corner_px = std::max(worst_corner_px, std::hypot(seen.x - p->x(), seen.y - p->y()));
                                        }
                                      }
                                    });
  for (CameraSource* c : cameras) c->stop();
  ASSERT_TRUE(result) << result.error().message;
  for (const auto& reason : result->not_done) ADD_FAILURE() << reason;
  EXPECT_GT(cut_by_an_edge, 0) << "the script holds the board where it is cut by an image edge";
  EXPECT_GT(moving_sets, 0) << "and moves it";
  EXPECT_GT(sightings, 0);
  EXPECT_LT(worst_corner_px, 1.0) << "a corner found away from the true one (wrong order or a misdetection)";
  // Kept only while the person held the board still.
  ASSERT_GE(result->view_times.size(), 15u);
  expect_kept_only_while_held(*result, truth);
  // Measured: focal 0.044 %, principal point 0.37 px, rotation 0.052 deg, translation
  // 0.118 mm at worst (15 views); the bounds are about 1.5 times that, within the issue's
  // 0.5 %, 2 px, 0.1 deg and 0.5 mm.
  expect_cameras_within(*result, jig.spec(), truth, {0.07, 0.6, 0.08, 0.18});
}

// The same on a ChArUco board (its markers drawn by OpenCV, so its detector reads them): views
// count also when the board is cut by an image edge, every corner found is where its number
// says on the board, and the cameras meet the bounds.
// board/sim with its jig holding a ChArUco board: 8 x 6 squares of 20 mm, 15 mm DICT_4X4_50
// markers.
Result<Board> charuco_sim_board() {
  std::ifstream in(testing::source_dir() / "board/sim/board.json");
  json doc = json::parse(in);
  doc["sim"]["jig"] = {{"pattern", "charuco"}, {"squares", {8, 6}}, {"square_mm", 20}, {"marker_mm", 15}, {"dictionary", "DICT_4X4_50"}};
  return parse_board(doc, testing::source_dir() / "board/sim/board.json");
}

TEST(LiveCalibration, AChArUcoBoardCountsAlsoWhereAnEdgeCutsIt) {
  auto board = charuco_sim_board();
  ASSERT_TRUE(board) << board.error().message;
  ScriptedBench bench;
  ASSERT_NO_FATAL_FAILURE(start_bench(*board, bench));
  const sim::Truth& truth = bench.rig->truth();
  CheckerboardJig& jig = bench.rig->checkerboard_jig();
  ASSERT_TRUE(jig.spec().charuco());
  const std::vector<CameraSource*>& cameras = bench.cameras;

  calib::LiveCaptureOptions options;
  options.profiles = board->cameras;
  int partial_sightings = 0, corners_seen = 0, corners_off = 0;
  double worst_corner_px = 0;
  auto result = calib::capture_live(cameras, bench.rig->clock(), jig.spec(), options,
                                    [&](const calib::LiveFrameSet& set, const calib::GuidedCapture&) {
                                      const auto corners = truth.jig().corners_board();
                                      for (size_t c = 0; c < cameras.size(); ++c) {
                                        if (!set.sightings[c]) continue;
                                        const calib::BoardCorners& seen = *set.sightings[c];
                                        // Where the board was when this camera's frame was taken.
                                        const auto at_frame = truth.jig_script_at(set.times[c]);
                                        ASSERT_TRUE(at_frame);
                                        partial_sightings += seen.size() < corners.size();
                                        const sim::CameraTruth& cam = truth.cameras()[c];
                                        for (size_t k = 0; k < seen.size(); ++k) {
                                          const auto id = static_cast<size_t>(seen.id(k));
                                          ASSERT_LT(id, corners.size());
                                          auto p = cam.model.project(cam.camera_from_rig * (at_frame->rig_from_board * corners[id]));
                                          ASSERT_TRUE(p);
                                          const double off = std::hypot(seen[k].x - p->x(), seen[k].y - p->y());
                                          worst_corner_px = std::max(worst_corner_px, off);
                                          ++corners_seen;
                                          corners_off += off > 1.0;
                                        }
                                      }
                                    });
  for (CameraSource* c : cameras) c->stop();
  ASSERT_TRUE(result) << result.error().message;
  for (const auto& reason : result->not_done) ADD_FAILURE() << reason;
  EXPECT_GT(partial_sightings, 0) << "boards cut by an image edge are seen in part";
  // Measured: 102 of 36,378 corners more than 1 px from the truth (OpenCV
  // refines ChArUco corners in windows kept clear of the markers, a few pixels wide), the
  // worst 3.8 px, in single frames (a still board's are averaged over the frames it was
  // still). A corner given the wrong number would be a square (20 px and more) away.
  std::printf("ChArUco corners: %d of %d over 1 px from the truth, the worst %.2f px\n", corners_off, corners_seen, worst_corner_px);
  EXPECT_LT(worst_corner_px, 5.5) << "a corner found away from where its number puts it";
  EXPECT_LT(corners_off, corners_seen / 200) << "under 0.5 % of the corners over 1 px away";
  size_t partial_views = 0;
  for (const auto& o : result->observations) {
    for (const auto& v : o.views) partial_views += v.ids.size() < truth.jig().corners_board().size();
  }
  EXPECT_GT(partial_views, 0u) << "views in part are kept";
  expect_kept_only_while_held(*result, truth);
  std::printf("ChArUco: %zu views over %d frame sets, %zu of the cameras' views in part\n", result->view_times.size(),
              result->frame_sets, partial_views);

  // Measured: focal 0.075 %, principal point 1.23 px, rotation 0.065 deg, translation
  // 0.212 mm at worst (15 views, 28 of the cameras' 60 in part); the bounds are about 1.5
  // times that, within the 0.5 %, 2 px, 0.1 deg and 0.5 mm.
  expect_cameras_within(*result, jig.spec(), truth, {0.11, 1.85, 0.1, 0.32});
}

// Photographs of a ChArUco board, one folder per camera, as a technician takes them: the
// command finds the corners by the markers and calibrates within the camera bounds.
TEST(Calibrate, CamerasFromPhotographsOfAChArUcoBoard) {
  auto board = charuco_sim_board();
  ASSERT_TRUE(board) << board.error().message;
  SteppedClock clock;
  auto rig = sim::Rig::create(*board, clock);
  ASSERT_TRUE(rig) << rig.error().message;
  CheckerboardJig& jig = (*rig)->checkerboard_jig();
  const std::vector<CameraSource*> cameras = (*rig)->camera_sources();
  ASSERT_TRUE(start_cameras(cameras));
  testing::TempDir dir;
  for (int pose = 0; pose < jig.pose_count(); ++pose) {
    ASSERT_TRUE(jig.present(pose));
    for (CameraSource* c : cameras) {
      ASSERT_TRUE(c->next_frame());  // the frame the move may have overlapped
      auto frame = c->next_frame();
      ASSERT_TRUE(frame) << frame.error().message;
      std::filesystem::create_directories(dir / "photos" / c->name());
      ASSERT_TRUE(cv::imwrite((dir / "photos" / c->name() / fmt::format("{:02d}.png", pose)).string(), frame->image));
    }
  }
  ASSERT_TRUE(jig.remove());
  for (CameraSource* c : cameras) c->stop();
  auto run = run_program({TOUCHSHELL_TOOL_PATH, "calibrate", "cameras", "--images", (dir / "photos").string(), "--squares", "8,6",
                          "--square-mm", "20", "--pattern", "charuco", "--marker-mm", "15", "--dictionary", "DICT_4X4_50", "--out",
                          (dir / "out").string()});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const json report = json::parse(testing::read_file(dir / "out" / "report.json"));
  EXPECT_EQ(report.at("checkerboard").at("pattern"), "charuco");
  EXPECT_EQ(report.at("checkerboard").at("dictionary"), "DICT_4X4_50");
  auto cameras_read = calib::read_cameras_json(dir / "out" / "cameras.json");
  ASSERT_TRUE(cameras_read) << cameras_read.error().message;
  auto errors = eval::camera_errors(*cameras_read, (*rig)->truth());
  ASSERT_TRUE(errors) << errors.error().message;
  for (const auto& e : *errors) {
    SCOPED_TRACE(e.name);
    std::printf("photographs, ChArUco: %s: focal %.3f %%, principal point %.2f px, rotation %.4f deg, translation %.3f mm\n",
                e.name.c_str(), e.focal_error_pct, e.principal_point_error_px, e.rotation_error_deg, e.translation_error_mm);
    // Measured: focal 0.093 %, principal point 1.16 px, rotation 0.053 deg, translation
    // 0.180 mm at worst (24 poses, one frame each); the bounds are about 1.5 times that.
    EXPECT_LE(e.focal_error_pct, 0.14);
    EXPECT_LE(e.principal_point_error_px, 1.75);
    EXPECT_LE(e.rotation_error_deg, 0.08);
    EXPECT_LE(e.translation_error_mm, 0.27);
  }
}

// A ChArUco board on the command line must say its markers; a board that cannot be printed
// is named with what is wrong, before any camera is opened.
TEST(Calibrate, AChArUcoBoardOnTheCommandLineSaysItsMarkers) {
  testing::TempDir dir;
  const std::string board = (testing::source_dir() / "board/sim").string();
  auto no_marker = run_program({TOUCHSHELL_TOOL_PATH, "calibrate", "cameras", "--board", board, "--live", "--squares", "8,6",
                                "--square-mm", "20", "--pattern", "charuco", "--out", dir.path().string()});
  EXPECT_EQ(no_marker.exit_code, 2) << no_marker.err;
  EXPECT_NE(no_marker.err.find("--pattern charuco needs --marker-mm"), std::string::npos) << no_marker.err;
  auto too_small = run_program({TOUCHSHELL_TOOL_PATH, "calibrate", "cameras", "--board", board, "--live", "--squares", "12,10",
                                "--square-mm", "20", "--pattern", "charuco", "--marker-mm", "15", "--dictionary", "DICT_4X4_50",
                                "--out", dir.path().string()});
  EXPECT_EQ(too_small.exit_code, 2) << too_small.err;
  EXPECT_NE(too_small.err.find("the board prints 60 markers but DICT_4X4_50 holds 50"), std::string::npos) << too_small.err;
  auto stray = run_program({TOUCHSHELL_TOOL_PATH, "calibrate", "cameras", "--board", board, "--live", "--marker-mm", "15", "--out",
                            dir.path().string()});
  EXPECT_EQ(stray.exit_code, 2) << stray.err;
  EXPECT_NE(stray.err.find("describe the board given with --squares"), std::string::npos) << stray.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "cameras.json"));
}

}  // namespace
}  // namespace touchshell
