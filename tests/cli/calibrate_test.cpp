// touchshell calibrate cameras and touchshell eval calibration, as a technician runs them on
// the simulated bench: the acceptance bounds of camera calibration.
#include <gtest/gtest.h>

#include <map>

#include <nlohmann/json.hpp>

#include <opencv2/imgcodecs.hpp>

#include "scan_bounds.h"
#include "test_support.h"

namespace touchshell {
namespace {

using nlohmann::json;
using testing::run_program;

// What `touchshell eval touch` must show, each about 1.5 times what the shell measures on
// seeds 1 to 3 of its board (the rates: 1.5 times their shortfall), so that a regression
// fails. Contacts and drags never see a frame with a touch beyond the fingers; the extra
// touches counted over the whole run are held at max_extra_touches.
struct TouchBounds {
  double recall = 0.99;
  double pro2_mean_px = 3.0;
  double gfx3_mean_mm = 1.5;
  double all_five_rate = 0.99;  // frames of the five-finger drags with all five down
  int max_extra_touches = 0;
};

// The default head (board/sim, seed 1) measures recall 100 %, PRO2 0.60 px, GFX3 0.18 mm,
// all five fingers in every frame and no extra touch (seeds 2 and 3 of the board and of the
// test: 0.60 px, 0.18 and 0.21 mm, the same rates).
constexpr TouchBounds kDefaultHeadTouch{0.995, 0.9, 0.3, 0.995, 0};
// Igea, seeds 1 to 3: recall 100 %, PRO2 1.39 to 1.41 px, GFX3 0.36 to 0.38 mm, all five
// in 99.05 to 100 % of the frames, no extra touch.
constexpr TouchBounds kIgeaTouch{0.995, 2.1, 0.57, 0.985, 0};
// Suzanne, seeds 1 to 3: recall 99.1 to 100 %, PRO2 1.26 to 1.29 px, GFX3 0.33 to 0.41 mm,
// all five in 99.7 to 100 %, one or two extra touches a run, never during a contact or a
// drag.
constexpr TouchBounds kSuzanneTouch{0.986, 1.95, 0.61, 0.995, 3};

// touchshell eval touch on a calibration folder: recall, accuracy, hovers, a palm, five
// fingers and ID switches.
void expect_touch_within(const std::string& board, const std::filesystem::path& calibration, const TouchBounds& bounds) {
  const std::filesystem::path out = calibration / "eval_touch";
  auto eval = run_program({TOUCHSHELL_TOOL_PATH, "eval", "touch", "--board", board, "--calibration", calibration.string(), "--out", out.string()});
  ASSERT_EQ(eval.exit_code, 0) << eval.err;
  EXPECT_TRUE(std::filesystem::exists(out / "eval_touch.png"));
  const json r = json::parse(testing::read_file(out / "eval.json"));
  SCOPED_TRACE(eval.out);
  EXPECT_GE(r.at("targets").get<int>(), 600);
  EXPECT_GE(r.at("recall").get<double>(), bounds.recall);
  EXPECT_LE(r.at("pro2_px").at("mean").get<double>(), bounds.pro2_mean_px);
  EXPECT_LE(r.at("gfx3_mm").at("mean").get<double>(), bounds.gfx3_mean_mm);
  for (const char* key : {"mean", "sd", "p95", "mean_trim90", "sd_trim90"}) {
    EXPECT_TRUE(r.at("pro2_px").contains(key) && r.at("gfx3_mm").contains(key)) << key;
  }
  EXPECT_LE(r.at("hover_false_touch_rate").at("5mm").get<double>(), 0.01);
  EXPECT_LE(r.at("hover_false_touch_rate").at("10mm").get<double>(), 0.01);
  EXPECT_LE(r.at("hover_false_touch_rate").at("palm_20mm").get<double>(), 0.01);
  EXPECT_GE(r.at("multitouch_all_detected_rate").get<double>(), bounds.all_five_rate);
  EXPECT_EQ(r.at("id_switches").get<int>(), 0);
  EXPECT_LE(r.at("extra_touches").get<int>(), bounds.max_extra_touches);
  EXPECT_EQ(r.at("multitouch").at("frames_with_extra_touches").get<int>(), 0);
}

// `touchshell content fit` on a calibration: the ICP's residual within `rms_mm` and at
// least `min_skin_fraction` of the skin's rays meeting the scan, each about 1.5 times what
// the shell measures on seeds 1 to 3 of its board (docs/rendering.md has the figures).
// With `board` (a sim shell whose landmarks the sim knows), also the fitted face's landmarks
// against the shell's: the median within `landmark_median_mm`, the worst within
// `landmark_worst_mm`.
struct FitBounds {
  double rms_mm;
  double min_skin_fraction;
  std::string board;
  double landmark_median_mm = 0, landmark_worst_mm = 0;
};

void expect_fit_within(const std::filesystem::path& calibration, const std::string& content, const FitBounds& bounds) {
  std::vector<std::string> args = {TOUCHSHELL_TOOL_PATH, "content", "fit", "--calibration", calibration.string(), "--out",
                                   (calibration / "fitted.glb").string()};
  if (!content.empty()) args.insert(args.end(), {"--content", content});
  if (!bounds.board.empty()) args.insert(args.end(), {"--board", bounds.board});
  auto fit = run_program(args);
  ASSERT_EQ(fit.exit_code, 0) << fit.err;
  const json out = json::parse(fit.out), f = out.at("fit");
  EXPECT_LE(f.at("icp_rms_mm").get<double>(), bounds.rms_mm) << fit.out;
  EXPECT_GE(f.at("skin_on_scan").get<double>(), bounds.min_skin_fraction * f.at("skin_vertices").get<double>()) << fit.out;
  EXPECT_TRUE(std::filesystem::exists(calibration / "fitted.glb"));
  if (!bounds.board.empty()) {
    const json& l = out.at("landmarks_against_the_shell");
    EXPECT_LE(l.at("median_mm").get<double>(), bounds.landmark_median_mm) << fit.out;
    EXPECT_LE(l.at("worst_mm").get<double>(), bounds.landmark_worst_mm) << fit.out;
  }
}

// touchshell eval render on a calibration folder: drawing through the calibrated projector
// lands near where the calibrated table says, `statistic` of the dots within `bound_px`
// (the rendering issue's bound is 1.5 px). The default head's every dot is held at about 1.5
// times its worst on seeds 1 to 3 (0.38 to 0.46 px); the scanned heads' p95 at the issue's
// bound (Igea 0.67 to 1.30 px; Suzanne 0.81 px on seed 1, its board's, but 1.77 and 1.59 on
// seeds 2 and 3: the dots where the calibrated table is least sure, docs/rendering.md).
void expect_render_within(const std::string& board, const std::filesystem::path& calibration, const char* statistic, double bound_px) {
  auto eval = run_program({TOUCHSHELL_TOOL_PATH, "eval", "render", "--board", board, "--calibration", calibration.string()});
  ASSERT_EQ(eval.exit_code, 0) << eval.err;
  const json r = json::parse(eval.out);
  EXPECT_GT(r.at("seen").get<int>(), 100) << eval.out;
  EXPECT_LE(r.at(statistic).get<double>(), bound_px) << eval.out;
}

// `touchshell patient exam` on a calibration, under three sets of findings with the left
// affected: sensory 1 and 2, and extinction 1. Each of its eight single touches must be
// felt in its own region on its own side; the left gets "dull", nothing, or its name; both
// cheeks at once are one stimulus.
void expect_exam_on(const std::string& board, const std::filesystem::path& calibration) {
  for (const auto& [findings, left_reason] : std::vector<std::pair<std::string, std::string>>{
           {R"({"affected": "left", "sensory": 1})", "dull"}, {R"({"affected": "left", "sensory": 2})", "no_sensation"}, {R"({"affected": "left", "extinction": 1})", "named"}}) {
    SCOPED_TRACE(findings);
    auto exam = run_program({TOUCHSHELL_TOOL_PATH, "patient", "exam", "--board", board, "--calibration", calibration.string(), "--findings", findings});
    ASSERT_EQ(exam.exit_code, 0) << exam.err;
    const json j = json::parse(exam.out);
    ASSERT_EQ(j.at("single").size(), 8u);
    for (const json& spot : j.at("single")) {
      const std::string name = spot.at("spot");
      SCOPED_TRACE(name);
      ASSERT_EQ(spot.at("sensed"), 1) << spot.dump();
      const json& touch = spot.at("touches").at(0);
      const bool left = name.find("left") != std::string::npos;
      EXPECT_EQ(touch.at("side"), left ? "left" : "right");
      EXPECT_EQ(touch.at("reason"), left ? left_reason : "named");
      const std::map<std::string, std::string> named = {{"forehead", "That's my forehead."},
                                                        {"lip_upper", "That's my upper lip."},
                                                        {"chin", "You're touching my chin."},
                                                        {"cheek_left", "You're touching my left cheek."},
                                                        {"cheek_right", "You're touching my right cheek."}};
      ASSERT_TRUE(named.contains(touch.at("region").get<std::string>())) << touch.dump();
      const std::string region = name.starts_with("forehead") ? "forehead" : name.starts_with("upper lip") ? "lip_upper" : name.starts_with("chin") ? "chin"
                                 : left ? "cheek_left" : "cheek_right";
      EXPECT_EQ(touch.at("region"), region);
      const std::string expected_said = !left || left_reason == "named" ? named.at(touch.at("region").get<std::string>())
                                        : left_reason == "dull"          ? "It feels a bit dull on this side."
                                                                         : "";
      EXPECT_EQ(spot.at("said"), expected_said);
    }
    const json& both = j.at("double_stimulation");
    ASSERT_EQ(both.at("sensed"), 2) << both.dump();
    EXPECT_EQ(both.at("stimuli"), 1);  // one stimulus in the log
    const std::string said = both.at("said");
    // Not felt on the left, or extinguished: only the right is named.
    EXPECT_EQ(said, left_reason == "dull" ? "You're touching both my cheeks. It feels duller on the left." : "You're touching my right cheek.");
    EXPECT_EQ(both.at("touches").at(0).at("reason"), left_reason == "named" ? "extinguished" : left_reason);
  }
}

// The one command on the default head, as a technician runs it: cameras from the jig, the
// scan, the projector and the lookup table, then every stage against the truth with the
// bounds of both calibration issues.
TEST(Calibrate, TheWholeCalibrationOnTheSimBenchMeetsTheBounds) {
  testing::TempDir dir;
  const std::string board = (testing::source_dir() / "board/sim").string();
  auto calibrate = run_program({TOUCHSHELL_TOOL_PATH, "calibrate", "--board", board, "--out", dir.path().string()});
  ASSERT_EQ(calibrate.exit_code, 0) << calibrate.err;
  EXPECT_NE(calibrate.err.find("step 3/3"), std::string::npos) << calibrate.err;  // progress on the terminal
  for (const char* file : {"cameras.json", "camera_cam0.yml", "camera_cam3.yml", "report.json", "lut.bin", "surface.ply",
                           "calibration.json", "projector_proj0.yml", "pictures/lut_projector_coverage.png",
                           "pictures/lut_confidence_cam0.png", "pictures/decoded_cam0.png"}) {
    EXPECT_TRUE(std::filesystem::exists(dir / file)) << file;
  }
  const json report = json::parse(testing::read_file(dir / "report.json"));
  EXPECT_TRUE(report.at("ok").get<bool>());
  EXPECT_TRUE(report.at("failures").empty());
  ASSERT_EQ(report.at("cameras").size(), 4u);
  // Held near what the default head measures (seeds 1 to 3 of the board: cameras 0.060 to
  // 0.072 px, the projector 0.195 to 0.210 px), not at the issue's 0.3 and 0.5 px.
  for (const auto& c : report.at("cameras")) {
    EXPECT_LE(c.at("rms_px").get<double>(), 0.11) << c.at("name");
  }
  EXPECT_LE(report.at("projector").at("rms_px").get<double>(), 0.32);
  EXPECT_EQ(report.at("lut").at("file").get<std::string>(), "lut.bin");
  EXPECT_LE(report.at("lut").at("bytes").get<double>(), 64e6);  // the issue's memory bound
  EXPECT_EQ(report.at("lut").at("bytes").get<uintmax_t>(), std::filesystem::file_size(dir / "lut.bin"));
  EXPECT_GT(report.at("lut").at("build_s").get<double>(), 0);
  for (const char* key : {"capture", "camera_calibration", "scan_capture", "decode", "triangulation_and_surface",
                          "projector_calibration", "lut_build"}) {
    EXPECT_TRUE(report.at("timings_s").contains(key)) << key;
  }

  auto eval = run_program({TOUCHSHELL_TOOL_PATH, "eval", "calibration", "--board", board, "--calibration", dir.path().string()});
  ASSERT_EQ(eval.exit_code, 0) << eval.err;
  const json truth = json::parse(testing::read_file(dir / "truth.json"));
  ASSERT_EQ(truth.at("cameras").size(), 4u);
  // Against the truth, about 1.5 times the worst of seeds 1 to 3 of the board (seed 1 is
  // this board's): camera focal 0.019 to 0.040 %, principal point 0.50 to 0.54 px, rotation
  // 0.038 to 0.072 degrees, translation 0.09 to 0.25 mm; the projector's focal 0.33 to
  // 0.46 %; its position 1.32 mm on seed 1 (1.81 and 2.02 mm on seeds 2 and 3: the least
  // sure figure, held at 1.5 times seed 1's); the table's camera -> projector median 0.163 to
  // 0.168 px, p95 0.60 to 0.61 px, projector -> surface 0.09 to 0.12 mm; the surface 0.09 to
  // 0.12 mm at the mean, 0.29 to 0.30 mm at p95.
  for (const auto& c : truth.at("cameras")) {
    SCOPED_TRACE(c.at("name").get<std::string>());
    EXPECT_LE(c.at("focal_error_pct").get<double>(), 0.06);
    EXPECT_LE(c.at("principal_point_error_px").get<double>(), 0.8);
    EXPECT_LE(c.at("rotation_error_deg").get<double>(), 0.11);
    EXPECT_LE(c.at("translation_error_mm").get<double>(), 0.38);
  }
  expect_scan_within(board, dir.path(), kIssueScanBounds);  // the surface is held closer below
  EXPECT_LE(truth.at("surface_mm").at("mean").get<double>(), 0.18) << eval.out;
  EXPECT_LE(truth.at("surface_mm").at("p95").get<double>(), 0.45) << eval.out;
  EXPECT_LE(truth.at("projector").at("focal_error_pct").get<double>(), 0.7) << eval.out;
  EXPECT_LE(truth.at("projector").at("position_error_mm").get<double>(), 2.0) << eval.out;
  EXPECT_LE(truth.at("lut").at("cam_to_pro_px").at("median").get<double>(), 0.25) << eval.out;
  EXPECT_LE(truth.at("lut").at("cam_to_pro_px").at("p95").get<double>(), 0.9) << eval.out;
  EXPECT_GT(truth.at("lut").at("cam_to_pro_px").at("samples").get<double>(), 100000) << eval.out;
  EXPECT_LE(truth.at("lut").at("pro_to_gfx_mm").at("mean").get<double>(), 0.18) << eval.out;
  expect_touch_within(board, dir.path(), kDefaultHeadTouch);
  expect_render_within(board, dir.path(), "max_px", 0.7);

  // The head content fits the scan: generated, written, read back and fitted.
  auto generate = run_program({TOUCHSHELL_TOOL_PATH, "content", "generate", "--out", (dir / "head.glb").string()});
  ASSERT_EQ(generate.exit_code, 0) << generate.err;
  // Seeds 1 to 3: residual 2.15 to 2.16 mm, 70 to 71 % of the skin on the scan (before
  // landmarks). With them, seed 1: residual 2.18 mm, the face's twelve landmarks 1.79 mm
  // from the shell's (median), 2.34 mm at worst; by the nose tip alone they were 16.8 and
  // 27.1 mm (2026-12-25, `content fit --board ... [--nose-only]`).
  expect_fit_within(dir.path(), (dir / "head.glb").string(), {3.0, 0.47, board, 2.7, 3.5});

  // The patient on this calibration: regions baked into its table, then a touch on the left
  // cheek, felt through the calibrated table, is named.
  auto regions = run_program({TOUCHSHELL_TOOL_PATH, "patient", "regions", "--board", board, "--calibration", dir.path().string()});
  ASSERT_EQ(regions.exit_code, 0) << regions.err;
  const json counts = json::parse(regions.out).at("projector_pixels");
  for (const char* r : {"forehead", "chin", "eye_left", "eye_right", "cheek_left", "cheek_right", "nose", "lip_upper", "lip_lower"}) {
    EXPECT_GT(counts.at(r).get<int>(), 1000) << r;
  }
  auto demo = run_program({TOUCHSHELL_TOOL_PATH, "patient", "demo", "--board", board, "--calibration", dir.path().string(), "--out",
                           (dir / "demo").string()});
  ASSERT_EQ(demo.exit_code, 0) << demo.err;
  const json answer = json::parse(demo.out);
  EXPECT_EQ(answer.at("touched_region").get<std::string>(), "cheek_left");
  EXPECT_EQ(answer.at("answer").get<std::string>(), "You're touching my left cheek.");
  EXPECT_TRUE(std::filesystem::exists(dir / "demo/mode_switch.png"));
  // The exam by touch on this calibration's table (#21): sensory loss by the side of the
  // face on the forehead, lip and chin, and double stimulation on the cheeks.
  expect_exam_on(board, dir.path());

  // The calibration drives the virtual projector: the fitted head drawn through it, and seen.
  auto render = run_program({TOUCHSHELL_TOOL_PATH, "render", "snapshot", "--calibration", dir.path().string(), "--board", board, "--out",
                             (dir / "render").string(), "--pose", "smile"});
  ASSERT_EQ(render.exit_code, 0) << render.err;
  const cv::Mat projected = cv::imread((dir / "render/projector.png").string(), cv::IMREAD_GRAYSCALE);
  ASSERT_EQ(projected.cols, 1920);
  EXPECT_GT(cv::mean(projected(cv::Rect(760, 340, 400, 400)))[0], 60);  // the face in the middle
  EXPECT_LT(cv::mean(projected(cv::Rect(0, 0, 200, 200)))[0], 1);       // nothing beyond the shell
  EXPECT_TRUE(std::filesystem::exists(dir / "render/camera3.png"));
  auto bench = run_program({TOUCHSHELL_TOOL_PATH, "bench", "render", "--calibration", dir.path().string(), "--frames", "3", "--seconds", "0.5"});
  ASSERT_EQ(bench.exit_code, 0) << bench.err;
  const json timing = json::parse(bench.out);
  // What it reports, not how fast (a benchmark's figure): the frames asked for on this
  // thread, and the render thread drew the poses it was given.
  EXPECT_EQ(timing.at("this_thread").at("frames").get<int>(), 3);
  EXPECT_GT(timing.at("render_thread_60hz_readback").at("poses_published").get<int>(), 0);
  EXPECT_GT(timing.at("render_thread_60hz_readback").at("frames").get<int>(), 0);
}

// The one command on a board whose cameras are the real V4L2 backend (V4l2Camera over
// user-space devices fed by the sim rig, board/sim-v4l2): V4L2 negotiation, mmap buffers and
// timestamps, the GPIO switching and the latency measured on that chain, the decoding and
// the table, held to the default head's bounds of #19 (about 1.5 times what board/sim
// measures: LUT median 0.16 px, PRO2 0.60 px, GFX3 0.18 mm).
TEST(Calibrate, OnABoardWhoseCamerasAreTheV4l2BackendMeetsTheDefaultHeadsBounds) {
  testing::TempDir dir;
  const std::string board = (testing::source_dir() / "board/sim-v4l2").string();
  auto calibrate = run_program({TOUCHSHELL_TOOL_PATH, "calibrate", "--board", board, "--out", dir.path().string()});
  ASSERT_EQ(calibrate.exit_code, 0) << calibrate.err;
  EXPECT_NE(calibrate.err.find("camera cam3 (user-space V4L2 over sim camera cam3): GREY 640x480 at 60 fps, 4 buffers"), std::string::npos)
      << calibrate.err;
  auto eval = run_program({TOUCHSHELL_TOOL_PATH, "eval", "calibration", "--board", board, "--calibration", dir.path().string()});
  ASSERT_EQ(eval.exit_code, 0) << eval.err;
  const json truth = json::parse(testing::read_file(dir / "truth.json"));
  EXPECT_LE(truth.at("lut").at("cam_to_pro_px").at("median").get<double>(), 0.25) << eval.out;
  const std::filesystem::path out = dir / "eval_touch";
  auto touch = run_program({TOUCHSHELL_TOOL_PATH, "eval", "touch", "--board", board, "--calibration", dir.path().string(), "--out", out.string()});
  ASSERT_EQ(touch.exit_code, 0) << touch.err;
  const json r = json::parse(testing::read_file(out / "eval.json"));
  EXPECT_LE(r.at("pro2_px").at("mean").get<double>(), 0.9) << touch.out;
  EXPECT_LE(r.at("gfx3_mm").at("mean").get<double>(), 0.27) << touch.out;
  EXPECT_GE(r.at("recall").get<double>(), 0.99) << touch.out;
}

// The scanned heads pass every gate of the one command too, and what it made is held near
// what each measures: against the truth, in sensing, drawing and the content's fit.
struct ShellBounds {
  double projector_rms_px;      // the projector's calibration, report.json
  double lut_median_px;         // the table's camera -> projector median
  double pro_to_gfx_mean_mm;    // the table's projector -> surface mean
  double surface_mean_mm, surface_p95_mm;
  double projector_focal_pct, projector_position_mm, projector_principal_point_px;
  TouchBounds touch;
  FitBounds fit;
};

// About 1.5 times the worst of seeds 1 to 3 of each board (`touchshell calibrate`, then
// `eval calibration`, `eval touch`, `eval render` and `content fit`, measured 2026-12-21;
// docs/calibration.md, docs/sensing.md and docs/rendering.md have each seed's figures).
ShellBounds shell_bounds(const std::string& board) {
  // Igea: projector RMS 0.51 to 0.53 px; table 0.374 to 0.380 px, 0.22 to 0.24 mm; surface
  // 0.23 to 0.25 mm, p95 0.64 to 0.66 mm; projector focal 0.37 to 0.45 %, position 1.38 to
  // 1.78 mm, principal point 6.5 to 7.0 px; fit residual 2.46 to 2.52 mm with 51 % of the
  // skin on the scan before landmarks; with them 3.54 mm on seed 1 (2026-12-25), the
  // landmarks pulling the face off the surface's own best (her marks are not in the sim).
  if (board == "sim-igea") return {0.79, 0.57, 0.37, 0.37, 0.98, 0.67, 2.7, 10.5, kIgeaTouch, {5.0, 0.34, {}, 0, 0}};
  // Suzanne: projector RMS 0.57 to 0.58 px; table 0.339 to 0.353 px, 0.23 to 0.25 mm;
  // surface 0.24 to 0.26 mm, p95 0.80 to 0.93 mm; projector focal 0.30 to 0.40 %, position
  // 1.54 to 1.74 mm, principal point 1.3 to 1.8 px; the human template, only run through
  // her, 4.8 to 4.9 mm with 28 % of the skin on the scan.
  return {0.87, 0.53, 0.38, 0.39, 1.4, 0.6, 2.6, 2.7, kSuzanneTouch, {7.4, 0.19, {}, 0, 0}};
}

class CalibrateShell : public ::testing::TestWithParam<std::string> {};
INSTANTIATE_TEST_SUITE_P(Shells, CalibrateShell, ::testing::Values("sim-igea", "sim-suzanne"),
                         [](const auto& test_info) { return test_info.param.substr(4); });

TEST_P(CalibrateShell, PassesItsGates) {
  TOUCHSHELL_REQUIRE_SHARED_MESH(mesh, GetParam().substr(4) + ".obj");
  const ShellBounds bounds = shell_bounds(GetParam());
  testing::TempDir dir;
  const std::string board = (testing::source_dir() / "board" / GetParam()).string();
  auto calibrate = run_program({TOUCHSHELL_TOOL_PATH, "calibrate", "--board", board, "--out", dir.path().string()});
  ASSERT_EQ(calibrate.exit_code, 0) << calibrate.out << calibrate.err;
  const json report = json::parse(testing::read_file(dir / "report.json"));
  EXPECT_TRUE(report.at("ok").get<bool>()) << report.at("failures").dump();
  EXPECT_LE(report.at("projector").at("rms_px").get<double>(), bounds.projector_rms_px);

  auto eval = run_program({TOUCHSHELL_TOOL_PATH, "eval", "calibration", "--board", board, "--calibration", dir.path().string()});
  ASSERT_EQ(eval.exit_code, 0) << eval.err;
  const json truth = json::parse(testing::read_file(dir / "truth.json"));
  EXPECT_LE(truth.at("lut").at("cam_to_pro_px").at("median").get<double>(), bounds.lut_median_px) << eval.out;
  EXPECT_LE(truth.at("lut").at("pro_to_gfx_mm").at("mean").get<double>(), bounds.pro_to_gfx_mean_mm) << eval.out;
  EXPECT_LE(truth.at("surface_mm").at("mean").get<double>(), bounds.surface_mean_mm) << eval.out;
  EXPECT_LE(truth.at("surface_mm").at("p95").get<double>(), bounds.surface_p95_mm) << eval.out;
  EXPECT_LE(truth.at("projector").at("focal_error_pct").get<double>(), bounds.projector_focal_pct) << eval.out;
  EXPECT_LE(truth.at("projector").at("position_error_mm").get<double>(), bounds.projector_position_mm) << eval.out;
  EXPECT_LE(truth.at("projector").at("principal_point_error_px").get<double>(), bounds.projector_principal_point_px) << eval.out;
  EXPECT_EQ(truth.at("scan").at("wrong_ids").get<int>(), 0) << eval.out;

  expect_touch_within(board, dir.path(), bounds.touch);
  expect_render_within(board, dir.path(), "p95_px", 1.5);
  // The human template fits the scanned human head; Suzanne, a monkey, is only run through
  // it (docs/rendering.md says how far off it lands), but held where it lands.
  expect_fit_within(dir.path(), "", bounds.fit);
}

TEST(RenderSnapshot, NeedsACalibration) {
  testing::TempDir dir;
  auto run = run_program({TOUCHSHELL_TOOL_PATH, "render", "snapshot", "--calibration", dir.path().string(), "--out", (dir / "out").string()});
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_NE(run.err.find("calibration.json"), std::string::npos) << run.err;
}

TEST(RenderSnapshot, NamesABadPoseOrWeightBeforeDoingAnything) {
  testing::TempDir dir;
  const std::vector<std::string> base = {TOUCHSHELL_TOOL_PATH, "render", "snapshot", "--calibration", dir.path().string(), "--out", (dir / "out").string()};
  auto args = base;
  args.insert(args.end(), {"--pose", "wink"});
  auto pose = run_program(args);
  EXPECT_EQ(pose.exit_code, 1);
  EXPECT_NE(pose.err.find("--pose wink"), std::string::npos) << pose.err;
  EXPECT_NE(pose.err.find("lips_spread"), std::string::npos) << pose.err;  // lists the poses
  args = base;
  args.insert(args.end(), {"--weight", "jaw_open=wide"});
  auto weight = run_program(args);
  EXPECT_EQ(weight.exit_code, 1);
  EXPECT_NE(weight.err.find("--weight jaw_open=wide"), std::string::npos) << weight.err;
  args = base;
  args.insert(args.end(), {"--show", "movie"});
  auto show = run_program(args);
  EXPECT_EQ(show.exit_code, 1);
  EXPECT_NE(show.err.find("--show movie"), std::string::npos) << show.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "out"));
}

TEST(ContentFit, NamesAMissingContentFile) {
  testing::TempDir dir;
  auto run = run_program({TOUCHSHELL_TOOL_PATH, "content", "fit", "--calibration", dir.path().string(), "--content",
                          (dir / "nope.glb").string(), "--out", (dir / "fitted.glb").string()});
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_NE(run.err.find("nope.glb"), std::string::npos) << run.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "fitted.glb"));
}

TEST(Calibrate, NeedsABoardAndAFolder) {
  auto result = run_program({TOUCHSHELL_TOOL_PATH, "calibrate", "--board", (testing::source_dir() / "board/sim").string()});
  EXPECT_EQ(result.exit_code, 2);
  EXPECT_NE(result.err.find("--out"), std::string::npos) << result.err;
}

TEST(Calibrate, StageTwoNeedsTheScanFirst) {
  testing::TempDir dir;
  testing::write_file(dir / "cameras.json", R"({"format": 1, "cameras": []})");
  auto result = run_program({TOUCHSHELL_TOOL_PATH, "calibrate", "lut", "--board",
                             (testing::source_dir() / "board/sim").string(), "--calibration", dir.path().string()});
  EXPECT_EQ(result.exit_code, 1);
  EXPECT_NE(result.err.find("circles.json: cannot read (run the scan first)"), std::string::npos) << result.err;
  // Run again, the stage replaces its own failure instead of adding another.
  run_program({TOUCHSHELL_TOOL_PATH, "calibrate", "lut", "--board", (testing::source_dir() / "board/sim").string(),
               "--calibration", dir.path().string()});
  const json report = json::parse(testing::read_file(dir / "report.json"));
  EXPECT_FALSE(report.at("ok").get<bool>());
  EXPECT_EQ(report.at("failures").size(), 1u) << report.at("failures").dump();
}

TEST(CalibrateCameras, WithoutABoardNeedsTheCheckerboardSize) {
  testing::TempDir dir;
  auto result = run_program({TOUCHSHELL_TOOL_PATH, "calibrate", "cameras", "--images", dir.path().string(), "--out",
                             (dir / "out").string()});
  EXPECT_EQ(result.exit_code, 2);
  EXPECT_NE(result.err.find("--squares"), std::string::npos) << result.err;
}

TEST(CalibrateCameras, AnEmptyImageFolderSaysSo) {
  testing::TempDir dir;
  auto result = run_program({TOUCHSHELL_TOOL_PATH, "calibrate", "cameras", "--images", dir.path().string(),
                             "--squares", "10,7", "--square-mm", "25", "--out", (dir / "out").string()});
  EXPECT_EQ(result.exit_code, 1);
  EXPECT_NE(result.err.find("no images"), std::string::npos) << result.err;
}

TEST(EvalCalibration, NeedsASimBoardAndACalibration) {
  testing::TempDir dir;
  auto result = run_program({TOUCHSHELL_TOOL_PATH, "eval", "calibration", "--board",
                             (testing::source_dir() / "board/sim").string(), "--calibration", dir.path().string()});
  EXPECT_EQ(result.exit_code, 1);
  EXPECT_NE(result.err.find("cameras.json: cannot read"), std::string::npos) << result.err;
}

}  // namespace
}  // namespace touchshell
