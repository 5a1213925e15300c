// touchshell calibrate cameras and touchshell eval calibration, as a technician runs them on
// the simulated bench: the acceptance bounds of camera calibration.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <optional>

#include <opencv2/imgcodecs.hpp>

#include "scan_bounds.h"
#include "test_support.h"

namespace touchshell {
namespace {

using nlohmann::json;
using testing::run_program;

// What `touchshell eval touch` must show. The defaults are the touch-sensing issue's bounds,
// for the scanned shells; the default head is held near what it measures (kDefaultHeadTouch).
struct TouchBounds {
  double recall = 0.99;
  double pro2_mean_px = 3.0;
  double gfx3_mean_mm = 1.5;
  double all_five_rate = 0.99;  // frames of the five-finger drags with all five down
  bool no_extra_touches = false;  // no touch beyond the fingers, in contacts and in drags
};

// The default head (board/sim, seed 1) measures recall 100 %, PRO2 0.60 px, GFX3 0.18 mm,
// all five fingers in every frame and no extra touch (seeds 2 and 3 of the board and of the
// test: 0.60 px, 0.18 and 0.21 mm, the same rates); about 1.5 times that, so that a
// regression fails.
constexpr TouchBounds kDefaultHeadTouch{0.995, 0.9, 0.3, 0.995, true};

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
  if (bounds.no_extra_touches) {
    EXPECT_EQ(r.at("extra_touches").get<int>(), 0);
    EXPECT_EQ(r.at("multitouch").at("frames_with_extra_touches").get<int>(), 0);
  }
}

// touchshell eval render on a calibration folder: drawing through the calibrated projector
// lands within 1.5 camera px of where the calibrated table says (the rendering issue's
// bound), every dot on the default head (measured: at most 0.45 px), 95 % of them on the
// scanned heads (Igea 1.06, Suzanne 0.89 px; their worst, 3.5 and 2.3 px, sit where the
// calibrated table is least sure, docs/rendering.md).
// `touchshell content fit` on a calibration: the ICP's residual within `rms_mm` (none: not
// held, for a shell the template is not made for), and most of the skin's rays meeting the
// scan.
void expect_fit_within(const std::filesystem::path& calibration, const std::string& content, std::optional<double> rms_mm) {
  std::vector<std::string> args = {TOUCHSHELL_TOOL_PATH, "content", "fit", "--calibration", calibration.string(), "--out",
                                   (calibration / "fitted.glb").string()};
  if (!content.empty()) args.insert(args.end(), {"--content", content});
  auto fit = run_program(args);
  ASSERT_EQ(fit.exit_code, 0) << fit.err;
  const json f = json::parse(fit.out).at("fit");
  if (rms_mm) {
    EXPECT_LT(f.at("icp_rms_mm").get<double>(), *rms_mm) << fit.out;
  }
  EXPECT_GT(f.at("skin_on_scan").get<double>(), 0.2 * f.at("skin_vertices").get<double>()) << fit.out;
  EXPECT_TRUE(std::filesystem::exists(calibration / "fitted.glb"));
}

void expect_render_within_issue_bounds(const std::string& board, const std::filesystem::path& calibration, const char* statistic) {
  auto eval = run_program({TOUCHSHELL_TOOL_PATH, "eval", "render", "--board", board, "--calibration", calibration.string()});
  ASSERT_EQ(eval.exit_code, 0) << eval.err;
  const json r = json::parse(eval.out);
  EXPECT_GT(r.at("seen").get<int>(), 100) << eval.out;
  EXPECT_LE(r.at(statistic).get<double>(), 1.5) << eval.out;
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
  expect_scan_within_issue_bounds(board, dir.path());
  EXPECT_LE(truth.at("surface_mm").at("mean").get<double>(), 0.18) << eval.out;
  EXPECT_LE(truth.at("surface_mm").at("p95").get<double>(), 0.45) << eval.out;
  EXPECT_LE(truth.at("projector").at("focal_error_pct").get<double>(), 0.7) << eval.out;
  EXPECT_LE(truth.at("projector").at("position_error_mm").get<double>(), 2.0) << eval.out;
  EXPECT_LE(truth.at("lut").at("cam_to_pro_px").at("median").get<double>(), 0.25) << eval.out;
  EXPECT_LE(truth.at("lut").at("cam_to_pro_px").at("p95").get<double>(), 0.9) << eval.out;
  EXPECT_GT(truth.at("lut").at("cam_to_pro_px").at("samples").get<double>(), 100000) << eval.out;
  EXPECT_LE(truth.at("lut").at("pro_to_gfx_mm").at("mean").get<double>(), 0.18) << eval.out;
  expect_touch_within(board, dir.path(), kDefaultHeadTouch);
  expect_render_within_issue_bounds(board, dir.path(), "max_px");

  // The head content fits the scan: generated, written, read back and fitted.
  auto generate = run_program({TOUCHSHELL_TOOL_PATH, "content", "generate", "--out", (dir / "head.glb").string()});
  ASSERT_EQ(generate.exit_code, 0) << generate.err;
  expect_fit_within(dir.path(), (dir / "head.glb").string(), 3.0);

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

// The scanned and the cartoon heads pass every gate of the one command too, and sensing on
// what it made meets the touch bounds.
class CalibrateShell : public ::testing::TestWithParam<std::string> {};
INSTANTIATE_TEST_SUITE_P(Shells, CalibrateShell, ::testing::Values("sim-igea", "sim-suzanne"),
                         [](const auto& test_info) { return test_info.param.substr(4); });

TEST_P(CalibrateShell, PassesItsGates) {
  TOUCHSHELL_REQUIRE_SHARED_MESH(mesh, GetParam().substr(4) + ".obj");
  testing::TempDir dir;
  const std::string board = (testing::source_dir() / "board" / GetParam()).string();
  auto calibrate = run_program({TOUCHSHELL_TOOL_PATH, "calibrate", "--board", board, "--out", dir.path().string()});
  ASSERT_EQ(calibrate.exit_code, 0) << calibrate.out << calibrate.err;
  const json report = json::parse(testing::read_file(dir / "report.json"));
  EXPECT_TRUE(report.at("ok").get<bool>()) << report.at("failures").dump();
  expect_touch_within(board, dir.path(), TouchBounds{});
  expect_render_within_issue_bounds(board, dir.path(), "p95_px");
  // The human template fits the scanned human head; Suzanne, a monkey, is only run through
  // it (docs/rendering.md says how far off it lands).
  expect_fit_within(dir.path(), "", GetParam() == "sim-igea" ? std::optional<double>(3.5) : std::nullopt);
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
