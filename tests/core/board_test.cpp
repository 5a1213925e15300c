#include "touchshell/core/board.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "test_support.h"

namespace touchshell {
namespace {

using nlohmann::json;
using testing::TempDir;
using testing::write_file;

std::filesystem::path sim_board() { return testing::source_dir() / "board" / "sim" / "board.json"; }

json sim_board_json() { return json::parse(testing::read_file(sim_board())); }

// Writes `document` as <dir>/board.json and loads it.
Result<Board> load_copy(const TempDir& dir, const json& document) {
  write_file(dir / "board.json", document.dump(2));
  return load_board(dir / "board.json");
}

// The error must name the file and the field, and say what is wrong.
void expect_problem(const Result<Board>& result, const std::string& field_and_message) {
  ASSERT_FALSE(result) << "the broken board was accepted";
  EXPECT_NE(result.error().message.find("board.json: " + field_and_message), std::string::npos)
      << "got:\n" << result.error().message;
}

TEST(LoadBoard, TheSimBoardIsValid) {
  auto board = load_board(sim_board());
  ASSERT_TRUE(board) << board.error().message;
  EXPECT_EQ(board->name, "sim");
  ASSERT_EQ(board->cameras.size(), 4u);
  for (const auto& c : board->cameras) {
    EXPECT_EQ(c.backend, CameraBackend::sim);
    EXPECT_EQ(c.resolution, (ImageSize{640, 480}));
    EXPECT_EQ(c.fps, 60);
  }
  ASSERT_EQ(board->projectors.size(), 1u);
  EXPECT_EQ(board->projectors[0].resolution, (ImageSize{1920, 1080}));
  EXPECT_EQ(board->projectors[0].refresh_hz, 60);
  for (const char* role : {"ir_illuminator_0", "ir_illuminator_1", "ir_filter_0", "ir_filter_1",
                           "ir_filter_2", "ir_filter_3", "recalibrate_button", "status_led"}) {
    EXPECT_NE(board->gpio_line(role), nullptr) << role;
  }
  EXPECT_TRUE(board->gpio_line("recalibrate_button")->active_low);
  EXPECT_EQ(board->web.bind, "127.0.0.1");
  EXPECT_EQ(board->web.port, 8080);
  ASSERT_TRUE(board->sim);
  EXPECT_EQ(board->sim->shell.kind, ShellKind::procedural_head);
  EXPECT_EQ(board->sim->cameras.size(), 4u);
  EXPECT_EQ(board->sim->ir_illuminators.size(), 2u);
  EXPECT_EQ(board->sim->projector.latency_frames, 2);
  // Relative paths resolve against the board's folder.
  EXPECT_EQ(board->storage.directory, (testing::source_dir() / "var" / "sim").lexically_normal());
}

TEST(LoadBoard, EveryShippedBoardIsValid) {
  // The mesh boards point into ../shared/data; without it they cannot be valid.
  TOUCHSHELL_REQUIRE_SHARED_MESH(igea, "igea.obj");
  size_t boards = 0;
  for (const auto& entry : std::filesystem::directory_iterator(testing::source_dir() / "board")) {
    if (!std::filesystem::exists(entry.path() / "board.json")) continue;
    auto board = load_board(entry.path());
    EXPECT_TRUE(board) << board.error().message;
    ++boards;
  }
  EXPECT_GE(boards, 5u);
}

TEST(LoadBoard, AcceptsTheBoardFolder) {
  auto board = load_board(sim_board().parent_path());
  ASSERT_TRUE(board) << board.error().message;
  EXPECT_EQ(board->source_file.filename(), "board.json");
}

// The eight mistakes the foundation issue names, and a few more.

TEST(LoadBoard, MissingFieldIsNamed) {
  TempDir dir;
  json doc = sim_board_json();
  doc["cameras"][1].erase("fps");
  expect_problem(load_copy(dir, doc), "cameras[1].fps: missing; expected frames per second");
}

TEST(LoadBoard, WrongTypeShowsWhatWasExpectedAndWhatWasThere) {
  TempDir dir;
  json doc = sim_board_json();
  doc["cameras"][2]["resolution"] = "640x480";
  expect_problem(load_copy(dir, doc),
                 "cameras[2].resolution: expected [width, height] in pixels, got \"640x480\"");
}

TEST(LoadBoard, NegativeSizeIsRejected) {
  TempDir dir;
  json doc = sim_board_json();
  doc["projectors"][0]["resolution"] = json::array({-1920, 1080});
  expect_problem(load_copy(dir, doc), "projectors[0].resolution: [-1920,1080] is not a valid size");
}

TEST(LoadBoard, UnknownBackendListsTheKnownOnes) {
  TempDir dir;
  json doc = sim_board_json();
  doc["cameras"][0]["backend"] = "usb";
  expect_problem(load_copy(dir, doc),
                 "cameras[0].backend: unknown camera backend \"usb\" (use sim, v4l2, libcamera or replay)");
}

TEST(LoadBoard, DuplicateGpioLineNamesBothUses) {
  TempDir dir;
  json doc = sim_board_json();
  doc["gpio"][3]["line"] = 2;  // ir_filter_1 on ir_filter_0's line
  expect_problem(load_copy(dir, doc), "gpio[3].line: sim line 2 is already used by gpio[2] (ir_filter_0)");
}

TEST(LoadBoard, MissingMeshFileIsNamed) {
  TempDir dir;
  json doc = sim_board_json();
  doc["sim"]["shell"] = {{"kind", "mesh"}, {"mesh", "heads/nobody.obj"}, {"scale", 1000}};
  expect_problem(load_copy(dir, doc), "sim.shell.mesh: no such file " + (dir / "heads/nobody.obj").string());
}

TEST(LoadBoard, MeshPathResolvesAgainstTheBoardFolder) {
  TempDir dir;
  std::filesystem::create_directory(dir / "heads");
  write_file(dir / "heads/h.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  json doc = sim_board_json();
  doc["sim"]["shell"] = {{"kind", "mesh"}, {"mesh", "heads/h.obj"}, {"scale", 1000},
                         {"rotation_deg", {0, 180, 0}}, {"translation_mm", {0, 0, 10}}};
  auto board = load_copy(dir, doc);
  ASSERT_TRUE(board) << board.error().message;
  EXPECT_EQ(board->sim->shell.mesh, dir / "heads/h.obj");
  EXPECT_EQ(board->sim->shell.scale, 1000);
  EXPECT_EQ(board->sim->shell.rotation_deg.y(), 180);
}

TEST(LoadBoard, SubdivisionLevelsAreAnIntegerUpToFour) {
  TempDir dir;
  std::filesystem::create_directory(dir / "heads");
  write_file(dir / "heads/h.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  json doc = sim_board_json();
  doc["sim"]["shell"] = {{"kind", "mesh"}, {"mesh", "heads/h.obj"}, {"subdivisions", 2}};
  auto board = load_copy(dir, doc);
  ASSERT_TRUE(board) << board.error().message;
  EXPECT_EQ(board->sim->shell.subdivisions, 2);
  doc["sim"]["shell"]["subdivisions"] = 5;
  expect_problem(load_copy(dir, doc), "sim.shell.subdivisions: 5 is out of range");
}

TEST(LoadBoard, AFaceSeedVariesOnlyTheProceduralHead) {
  TempDir dir;
  json doc = sim_board_json();
  doc["sim"]["shell"] = {{"kind", "procedural_head"}, {"face_seed", 7}};
  auto board = load_copy(dir, doc);
  ASSERT_TRUE(board) << board.error().message;
  EXPECT_EQ(board->sim->shell.face_seed, 7);
  doc["sim"]["shell"] = {{"kind", "cartoon_head"}, {"face_seed", 7}};
  expect_problem(load_copy(dir, doc), "sim.shell.face_seed: only used when kind is \"procedural_head\"");
  doc["sim"]["shell"] = {{"kind", "procedural_head"}, {"face_seed", -1}};
  expect_problem(load_copy(dir, doc), "sim.shell.face_seed: -1 is out of range");
}

TEST(LoadBoard, UnreadableFileSaysSo) {
  TempDir dir;
  // A folder where the file should be: unreadable for every user, root included (a chmod
  // would not stop root, and the tests run as root in CI).
  std::filesystem::create_directories(dir / "b" / "board.json");
  auto result = load_board(dir / "b");
  ASSERT_FALSE(result);
  EXPECT_NE(result.error().message.find("board.json: cannot read the board file: it is a folder"),
            std::string::npos)
      << result.error().message;
  auto missing = load_board(dir / "none.json");
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().message.find("none.json: no such board file"), std::string::npos);
}

TEST(LoadBoard, InvalidJsonGivesLineAndColumn) {
  TempDir dir;
  write_file(dir / "board.json", "{\n  \"name\": \"x\",\n  \"cameras\": [,]\n}\n");
  auto result = load_board(dir / "board.json");
  ASSERT_FALSE(result);
  EXPECT_NE(result.error().message.find("board.json:3:15: invalid JSON"), std::string::npos)
      << result.error().message;
}

TEST(LoadBoard, UnknownFieldSuggestsTheClosestKnownOne) {
  TempDir dir;
  json doc = sim_board_json();
  doc["cameras"][0]["fsp"] = 60;
  expect_problem(load_copy(dir, doc), "cameras[0].fsp: unknown field (did you mean 'fps'?)");
}

// Each camera's fixed exposure and gain per mode; a control the format does not know is an
// error naming it, as is an exposure out of range.
TEST(LoadBoard, CameraControlProfilesPerMode) {
  TempDir dir;
  json doc = sim_board_json();
  doc["cameras"][1]["controls"] = {{"sensing", {{"exposure_us", 4000}}}, {"scan", {{"exposure_us", 12000}, {"gain", 2}}}};
  auto board = load_copy(dir, doc);
  ASSERT_TRUE(board) << board.error().message;
  const CameraProfiles& p = board->cameras[1].controls;
  ASSERT_TRUE(p.sensing && p.scan);
  EXPECT_FALSE(p.checkerboard);
  EXPECT_DOUBLE_EQ(p.sensing->exposure_us, 4000);
  EXPECT_FALSE(p.sensing->gain);
  EXPECT_DOUBLE_EQ(p.of(CameraMode::scan)->exposure_us, 12000);
  EXPECT_DOUBLE_EQ(*p.of(CameraMode::scan)->gain, 2);
  EXPECT_FALSE(board->cameras[0].controls.sensing) << "a camera without profiles is left as it is";

  doc["cameras"][1]["controls"]["scan"]["shutter_us"] = 100;
  doc["cameras"][1]["controls"]["checkerboard"] = {{"exposure_us", -5}};
  doc["cameras"][1]["controls"]["calibration"] = {{"exposure_us", 5}};
  auto broken = load_copy(dir, doc);
  expect_problem(broken, "cameras[1].controls.scan.shutter_us: unknown field");
  expect_problem(broken, "cameras[1].controls.checkerboard.exposure_us: -5 is out of range");
  expect_problem(broken, "cameras[1].controls.calibration: unknown field");
}

TEST(LoadBoard, DuplicateRoleAndFilterOfAMissingCamera) {
  TempDir dir;
  json doc = sim_board_json();
  doc["gpio"][1]["role"] = "ir_illuminator_0";
  doc["gpio"][5]["role"] = "ir_filter_7";
  auto result = load_copy(dir, doc);
  expect_problem(result, "gpio[1].role: \"ir_illuminator_0\" is already the role of gpio[0]");
  expect_problem(result, "gpio[5].role: \"ir_filter_7\" names camera 7, but the board has 4 camera(s)");
}

TEST(LoadBoard, OutOfRangeNumbersAndBadAddress) {
  TempDir dir;
  json doc = sim_board_json();
  doc["cameras"][3]["fps"] = 0;
  doc["web"]["port"] = 70000;
  doc["web"]["bind"] = "localhost:80";
  auto result = load_copy(dir, doc);
  expect_problem(result, "cameras[3].fps: 0 is out of range");
  expect_problem(result, "web.port: 70000 is out of range");
  expect_problem(result, "web.bind: \"localhost:80\" is not an IPv4 or IPv6 address");
}

TEST(LoadBoard, WebHostsAreHostNames) {
  TempDir dir;
  json doc = sim_board_json();
  doc["web"]["hosts"] = {"touchshell-3.local", "Head.Ward7.example"};
  auto board = load_copy(dir, doc);
  ASSERT_TRUE(board) << board.error().message;
  EXPECT_EQ(board->web.hosts, (std::vector<std::string>{"touchshell-3.local", "Head.Ward7.example"}));
  doc["web"]["hosts"] = {"ok.local", "evil.example:80", 7, "-bad", ""};
  auto result = load_copy(dir, doc);
  expect_problem(result, "web.hosts[1]: must be a host name");
  expect_problem(result, "web.hosts[2]: must be a host name");
  expect_problem(result, "web.hosts[3]: must be a host name");
  expect_problem(result, "web.hosts[4]: must be a host name");
}

TEST(LoadBoard, TuioAndSensingSections) {
  TempDir dir;
  json doc = sim_board_json();
  auto defaults = load_copy(dir, doc);
  ASSERT_TRUE(defaults) << defaults.error().message;
  EXPECT_TRUE(defaults->tuio.enabled);
  EXPECT_EQ(defaults->tuio.port, 3333);
  EXPECT_EQ(defaults->tuio.version, "1.1");
  EXPECT_TRUE(defaults->sensing_json.empty());

  doc["tuio"] = {{"host", "10.0.0.5"}, {"port", 3334}, {"version", "2.0"}};
  doc["sensing"] = {{"fusion", {{"min_peak_ratio", 2.0}}}};
  auto set = load_copy(dir, doc);
  ASSERT_TRUE(set) << set.error().message;
  EXPECT_EQ(set->tuio.host, "10.0.0.5");
  EXPECT_EQ(set->tuio.port, 3334);
  EXPECT_EQ(set->tuio.version, "2.0");
  EXPECT_EQ(json::parse(set->sensing_json)["fusion"]["min_peak_ratio"], 2.0);

  doc["tuio"] = {{"port", 0}, {"version", "3"}};
  doc["sensing"] = 5;
  auto bad = load_copy(dir, doc);
  expect_problem(bad, "tuio.port: 0 is out of range");
  expect_problem(bad, "tuio.version: \"3\" is not a TUIO version this sends");
  expect_problem(bad, "sensing: expected an object of settings");
}

TEST(LoadBoard, RoleNumbersMustNameARealCameraOrLight) {
  TempDir dir;
  json doc = sim_board_json();
  doc["gpio"][5]["role"] = "ir_filter_99999999999999999999";  // does not fit any integer
  doc["gpio"][1]["role"] = "ir_illuminator_2";                // the board has two lights
  auto result = load_copy(dir, doc);
  expect_problem(result, "gpio[5].role: \"ir_filter_99999999999999999999\" names camera");
  expect_problem(result, "gpio[1].role: \"ir_illuminator_2\" names an IR illuminator, but sim.ir_illuminators has 2");
}

TEST(LoadBoard, SimSectionMustMatchTheCameras) {
  TempDir dir;
  json doc = sim_board_json();
  doc["sim"]["cameras"].erase(3);
  expect_problem(load_copy(dir, doc), "sim.cameras: has 3 entries but the board has 4 cameras");
}

TEST(LoadBoard, EveryProblemIsReportedNotJustTheFirst) {
  TempDir dir;
  json doc = sim_board_json();
  doc["cameras"][0]["backend"] = "usb";
  doc["projectors"][0]["refresh_hz"] = "fast";
  doc.erase("storage");
  auto result = load_copy(dir, doc);
  ASSERT_FALSE(result);
  const std::string& message = result.error().message;
  EXPECT_EQ(std::count(message.begin(), message.end(), '\n'), 2) << message;
}

TEST(LoadBoard, RealBoardNeedsNoSimSection) {
  TempDir dir;
  json doc = {{"name", "bench"},
              {"cameras", {{{"backend", "v4l2"}, {"device", "/dev/video0"}, {"resolution", {640, 480}}, {"fps", 60}}}},
              {"projectors", {{{"backend", "kms"}, {"connector", "HDMI-A-1"}, {"resolution", {1920, 1080}}}}},
              {"gpio", {{{"role", "status_led"}, {"chip", "gpiochip0"}, {"line", 17}}}},
              {"storage", {{"directory", "/var/lib/touchshell"}}}};
  auto board = load_copy(dir, doc);
  ASSERT_TRUE(board) << board.error().message;
  EXPECT_FALSE(board->sim);
  EXPECT_EQ(board->projectors[0].device, "/dev/dri/card0");  // the documented default
  doc["sim"] = sim_board_json()["sim"];
  expect_problem(load_copy(dir, doc), "sim: only allowed when a camera or projector uses the sim backend");
}

}  // namespace
}  // namespace touchshell

namespace touchshell {
namespace {

TEST(LoadBoard, ShellsAreTheBoardsProfilesWithTheRigsShellForEach) {
  auto board = load_board(sim_board());
  ASSERT_TRUE(board) << board.error().message;
  ASSERT_EQ(board->shells.size(), 3u);
  EXPECT_EQ(board->shells[0].name, "human");
  ASSERT_TRUE(board->shells[0].sim_shell);
  EXPECT_EQ(board->shells[0].sim_shell->kind, ShellKind::procedural_head) << "without sim_shell: sim.shell";
  auto cartoon = board_with_shell(*board, "cartoon");
  ASSERT_TRUE(cartoon);
  EXPECT_EQ(cartoon->sim->shell.kind, ShellKind::cartoon_head);
  EXPECT_EQ(board->sim->shell.kind, ShellKind::procedural_head) << "the board itself is unchanged";
  auto none = board_with_shell(*board, "dragon");
  ASSERT_FALSE(none);
  EXPECT_NE(none.error().message.find("no shell 'dragon' (this board's shells: human, cartoon, plane)"), std::string::npos)
      << none.error().message;
  // A board without a list has one shell, named after the board.
  auto plane = load_board(testing::source_dir() / "board/sim-plane");
  ASSERT_TRUE(plane);
  ASSERT_EQ(plane->shells.size(), 1u);
  EXPECT_EQ(plane->shells[0].name, plane->name);
}

TEST(LoadBoard, BadShellsAreNamed) {
  TempDir dir;
  json doc = sim_board_json();
  doc["shells"] = json::array({{{"name", "Human Head"}}});
  expect_problem(load_copy(dir, doc), "shells[0].name: \"Human Head\": expected 1-32 of a-z");
  doc["shells"] = json::array({{{"name", "a"}}, {{"name", "a"}}});
  expect_problem(load_copy(dir, doc), "shells[1].name: \"a\" is there twice");
  doc["shells"] = json::array();
  expect_problem(load_copy(dir, doc), "shells: expected a list of at least one shell");
  doc["shells"] = json::array({{{"name", "a"}, {"sim_shell", {{"kind", "teapot"}}}}});
  expect_problem(load_copy(dir, doc), "shells[0].sim_shell.kind");
  doc["shells"] = json::array({{{"name", "a"}, {"colour", "red"}}});
  expect_problem(load_copy(dir, doc), "shells[0].colour: unknown field");
}

// The board a person holds up to calibrate the cameras: a checkerboard by default, a
// ChArUco board with its markers' size and dictionary; the sim jig takes the same fields.
TEST(LoadBoard, CalibrationTargetAndTheSimJigDescribeTheirBoard) {
  TempDir dir;
  json doc = sim_board_json();
  doc["calibration_target"] = {{"pattern", "charuco"}, {"squares", {8, 6}}, {"square_mm", 20}, {"marker_mm", 15}};
  doc["sim"]["jig"] = {{"squares", {9, 6}}, {"square_mm", 18}};
  auto board = load_copy(dir, doc);
  ASSERT_TRUE(board) << board.error().message;
  ASSERT_TRUE(board->calibration_target);
  EXPECT_TRUE(board->calibration_target->charuco());
  EXPECT_EQ(board->calibration_target->squares_x, 8);
  EXPECT_EQ(board->calibration_target->marker_mm, 15);
  EXPECT_EQ(board->calibration_target->dictionary, "DICT_5X5_100") << "the default dictionary";
  EXPECT_FALSE(board->sim->jig.board.charuco());
  EXPECT_EQ(board->sim->jig.board.squares_x, 9);
  EXPECT_EQ(board->sim->jig.board.square_mm, 18);
  EXPECT_FALSE(load_board(sim_board())->calibration_target) << "none unless the board file says";
}

TEST(LoadBoard, BadCalibrationTargetsAreNamed) {
  TempDir dir;
  json doc = sim_board_json();
  doc["calibration_target"] = {{"pattern", "charuco"}, {"squares", {8, 6}}, {"square_mm", 20}};
  expect_problem(load_copy(dir, doc), "calibration_target.marker_mm: missing");
  doc["calibration_target"]["marker_mm"] = 25;
  expect_problem(load_copy(dir, doc), "calibration_target.marker_mm: 25 mm: a marker must be smaller than its square (20 mm)");
  doc["calibration_target"]["marker_mm"] = 15;
  doc["calibration_target"]["dictionary"] = "DICT_9X9";
  expect_problem(load_copy(dir, doc), "calibration_target.dictionary: a 8 x 6 ChArUco board of 20 mm squares, 15 mm DICT_9X9 markers: unknown ArUco dictionary \"DICT_9X9\"");
  doc["calibration_target"]["squares"] = {12, 10};
  doc["calibration_target"]["dictionary"] = "DICT_4X4_50";
  expect_problem(load_copy(dir, doc), "calibration_target.dictionary: a 12 x 10 ChArUco board of 20 mm squares, 15 mm DICT_4X4_50 markers: the board prints 60 markers but DICT_4X4_50 holds 50");
  doc["calibration_target"] = {{"pattern", "circles"}, {"squares", {8, 6}}, {"square_mm", 20}};
  expect_problem(load_copy(dir, doc), "calibration_target.pattern: unknown pattern \"circles\" (use checkerboard or charuco)");
  doc["calibration_target"] = {{"squares", {8, 6}}, {"square_mm", 20}, {"marker_mm", 15}};
  expect_problem(load_copy(dir, doc), "calibration_target.marker_mm: only for a ChArUco board");
  doc["calibration_target"] = {{"square_mm", 20}};
  expect_problem(load_copy(dir, doc), "calibration_target.squares: missing");
}

TEST(LoadBoard, SimCameraTimingSaysWhenTheCamerasCaptureAndDeliver) {
  TempDir dir;
  json doc = sim_board_json();
  auto in_step = load_copy(dir, doc);
  ASSERT_TRUE(in_step) << in_step.error().message;
  EXPECT_EQ(in_step->sim->camera_timing.phase_spread_ms, 0);
  doc["sim"]["camera_timing"] = {{"phase_spread_ms", 3}, {"drift_ppm", 50}, {"delivery_skew_ms", 3}, {"delivery_jitter_ms", 1},
                                 {"trigger_jitter_us", 20}};
  auto free = load_copy(dir, doc);
  ASSERT_TRUE(free) << free.error().message;
  EXPECT_EQ(free->sim->camera_timing.phase_spread_ms, 3);
  EXPECT_EQ(free->sim->camera_timing.drift_ppm, 50);
  EXPECT_EQ(free->sim->camera_timing.delivery_jitter_ms, 1);
  EXPECT_EQ(free->sim->camera_timing.trigger_jitter_us, 20);

  // Whether a camera is triggered is the camera's own setting now.
  doc["sim"]["camera_timing"] = {{"sync", "triggered"}};
  expect_problem(load_copy(dir, doc), "sim.camera_timing.sync: unknown field");
  doc["sim"]["camera_timing"] = {{"delivery_skew_ms", -1}};
  expect_problem(load_copy(dir, doc), "sim.camera_timing.delivery_skew_ms: -1 is out of range");
}

TEST(LoadBoard, CamerasTriggeredExternallyNeedACameraTriggerThatFitsThem) {
  TempDir dir;
  json doc = sim_board_json();
  EXPECT_FALSE(load_copy(dir, doc)->camera_trigger);
  for (auto& c : doc["cameras"]) c["trigger"] = "external";
  expect_problem(load_copy(dir, doc), "camera_trigger: a camera has \"trigger\": \"external\", but the board has no camera_trigger to pulse it");
  doc["camera_trigger"] = {{"backend", "sim"}, {"pulse_us", 50}};
  auto triggered = load_copy(dir, doc);
  ASSERT_TRUE(triggered) << triggered.error().message;
  ASSERT_TRUE(triggered->camera_trigger);
  EXPECT_EQ(triggered->camera_trigger->backend, CameraTriggerBackend::sim);
  EXPECT_EQ(triggered->camera_trigger->pulse_us, 50);
  EXPECT_TRUE(triggered->cameras[2].external_trigger);
  EXPECT_EQ(triggered->camera_trigger_hz(), 60);

  json mixed = doc;
  mixed["cameras"][1]["fps"] = 30;
  expect_problem(load_copy(dir, mixed), "cameras[1].fps: 30 fps, but the cameras on camera_trigger run at 60: one pulse triggers them all");
  json wide = doc;
  wide["camera_trigger"]["pulse_us"] = 20000;
  expect_problem(load_copy(dir, wide), "camera_trigger.pulse_us: 20000 us does not fit in a frame period at 60 fps");
  json real = doc;
  real["camera_trigger"] = {{"backend", "pwm"}, {"chip", "pwmchip0"}, {"channel", 2}};
  expect_problem(load_copy(dir, real), "cameras[0].trigger: a sim camera cannot see a pwm camera_trigger's pulse");
  json no_chip = doc;
  no_chip["camera_trigger"] = {{"backend", "pwm"}};
  expect_problem(load_copy(dir, no_chip), "camera_trigger.chip: missing");
  json unknown = doc;
  unknown["cameras"][0]["trigger"] = "genlock";
  expect_problem(load_copy(dir, unknown), "cameras[0].trigger: unknown camera trigger \"genlock\" (use free_running or external)");
  // On a board with real devices: a PWM channel, never the sim's pulse.
  json pi = json::parse(testing::read_file(testing::source_dir() / "board" / "rpi5" / "board.json"));
  pi["storage"]["directory"] = (dir / "state").string();
  pi["cameras"][0]["trigger"] = "external";
  pi["cameras"][1]["trigger"] = "external";
  pi["camera_trigger"] = {{"backend", "pwm"}, {"chip", "pwmchip0"}, {"channel", 2}};
  auto pwm = load_copy(dir, pi);
  ASSERT_TRUE(pwm) << pwm.error().message;
  EXPECT_EQ(pwm->camera_trigger->chip, "pwmchip0");
  EXPECT_EQ(pwm->camera_trigger->channel, 2);
  EXPECT_FALSE(pwm->cameras[2].external_trigger) << "the USB cameras run free";
  pi["camera_trigger"]["backend"] = "sim";
  expect_problem(load_copy(dir, pi), "camera_trigger.backend: \"sim\" needs a sim board");
  json untriggered = sim_board_json();
  untriggered["camera_trigger"] = {{"backend", "sim"}};
  expect_problem(load_copy(dir, untriggered), "camera_trigger: no camera has \"trigger\": \"external\"; the pulse would trigger nothing");
}

}  // namespace
}  // namespace touchshell
