// touchshell sense on the sim board, heard by a real OSC receiver (liblo's oscdump): a
// scripted drag gives well-formed TUIO 1.1 2Dcur and 3Dcur bundles, and TUIO 2.0 frames,
// whose session IDs are alive while the finger is down and gone after it lifts. Also
// touchshell bench sense and touchshell eval touch's checks of their arguments.
#include <gtest/gtest.h>

#include <cmath>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fmt/format.h>

#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <sstream>
#include <thread>

#include "test_support.h"
#include "touchshell/core/board.h"
#include "touchshell/eval/calibration_eval.h"
#include "touchshell/sim/rig.h"

namespace touchshell {
namespace {

using nlohmann::json;
using testing::run_program;

// A calibration folder holding the true lookup table of the default sim board (tests may
// read the truth): sensing is what is under test here, not calibration.
const std::filesystem::path& true_calibration() {
  static testing::TempDir dir;  // removed at exit
  static const bool written = [] {
    auto board = load_board(testing::source_dir() / "board/sim");
    if (!board) throw std::runtime_error(board.error().message);
    SteppedClock clock;
    auto rig = sim::Rig::create(*board, clock);
    if (!rig) throw std::runtime_error(rig.error().message);
    auto lut = eval::true_lookup_table((*rig)->truth(), board->name);
    if (!lut) throw std::runtime_error(lut.error().message);
    if (auto s = lut->write(dir / "lut.bin"); !s) throw std::runtime_error(s.error().message);
    return true;
  }();
  (void)written;
  return dir.path();
}

// The default sim board's board.json, its state and audio kept out of the way in `dir`: a
// test edits it, then senses on it with sense_on().
json sim_board_doc(const testing::TempDir& dir) {
  auto doc = json::parse(testing::read_file(testing::source_dir() / "board/sim/board.json"));
  doc["storage"]["directory"] = (dir / "state").string();
  doc["audio"] = {{"backend", "none"}};
  return doc;
}

// touchshell sense for `seconds` on `doc`, written to dir/board.json, with the true table
// and its events in dir/events.jsonl.
testing::ProgramResult sense_on(const testing::TempDir& dir, const json& doc, const std::string& seconds) {
  testing::write_file(dir / "board.json", doc.dump());
  return run_program({TOUCHSHELL_TOOL_PATH, "sense", "--board", (dir / "board.json").string(), "--calibration",
                      true_calibration().string(), "--seconds", seconds, "--events", (dir / "events.jsonl").string()});
}

// oscdump listening on a free UDP port, its output in a file; stopped on destruction.
class OscDump {
 public:
  explicit OscDump(const std::filesystem::path& out) : out_(out) {
    if (std::system("command -v oscdump > /dev/null") != 0) {
      error_ = "oscdump is missing: install liblo-tools (toolchain/setup-host.sh does)";
      return;
    }
    port_ = 40000 + static_cast<int>(getpid() % 20000);
    pid_ = fork();
    if (pid_ == 0) {
      const std::string port = std::to_string(port_);
      if (!freopen(out_.c_str(), "w", stdout)) _exit(127);
      execlp("oscdump", "oscdump", "-L", port.c_str(), static_cast<char*>(nullptr));
      _exit(127);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(300));  // bound before anything is sent
  }
  ~OscDump() {
    if (pid_ > 0) {
      kill(pid_, SIGTERM);
      waitpid(pid_, nullptr, 0);
    }
  }
  int port() const { return port_; }
  const std::string& error() const { return error_; }
  std::vector<std::string> lines() const {
    std::vector<std::string> out;
    std::ifstream in(out_);
    for (std::string line; std::getline(in, line);) out.push_back(line);
    return out;
  }

 private:
  std::filesystem::path out_;
  int port_ = 0;
  pid_t pid_ = -1;
  std::string error_;
};

// One finger lands on the left cheek, drags toward the nose for 0.6 s and lifts.
std::string drag_scenario() {
  return R"({"actors": [{"name": "drag", "keys": [
      {"t": 0.0, "at": {"spot": "left_cheek"}, "height_mm": 10},
      {"t": 0.1, "height_mm": 0},
      {"t": 0.7, "at": {"spot": "nose_tip"}, "height_mm": 0},
      {"t": 0.8, "height_mm": 12},
      {"t": 1.2}]}]})";
}

// oscdump prints "<timetag> <path> <types> <arguments...>" per message.
struct OscLine {
  std::string tag, path, types;
  std::vector<std::string> args;
};
OscLine parse(const std::string& line) {
  std::istringstream in(line);
  OscLine l;
  in >> l.tag >> l.path >> l.types;
  for (std::string a; in >> a;) l.args.push_back(a);
  return l;
}

// touchshell sense on the drag, sending to `dump`; `extra` adds flags.
testing::ProgramResult sense_the_drag(const testing::TempDir& dir, const OscDump& dump, std::vector<std::string> extra = {}) {
  testing::write_file(dir / "drag.json", drag_scenario());
  std::vector<std::string> argv{TOUCHSHELL_TOOL_PATH, "sense", "--board", (testing::source_dir() / "board/sim").string(), "--calibration",
                                true_calibration().string(), "--scenario", (dir / "drag.json").string(), "--tuio",
                                fmt::format("127.0.0.1:{}", dump.port()), "--events", (dir / "events.jsonl").string()};
  argv.insert(argv.end(), extra.begin(), extra.end());
  auto run = run_program(argv);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));  // the last datagrams reach oscdump
  return run;
}

#define TOUCHSHELL_REQUIRE_OSCDUMP(dump)                \
  if (!(dump).error().empty()) {                        \
    if (testing::running_in_ci()) FAIL() << (dump).error(); \
    GTEST_SKIP() << (dump).error();                     \
  }

TEST(SenseCommand, SendsTuio11BundlesThatOscdumpReceives) {
  testing::TempDir dir;
  OscDump dump(dir / "osc.txt");
  TOUCHSHELL_REQUIRE_OSCDUMP(dump);
  auto run = sense_the_drag(dir, dump);
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const auto lines = dump.lines();
  ASSERT_GT(lines.size(), 20u) << "oscdump heard too little";

  // Bundles by profile: every message of one bundle shares the time tag.
  for (const std::string profile : {"/tuio/2Dcur", "/tuio/3Dcur"}) {
    SCOPED_TRACE(profile);
    std::vector<std::vector<OscLine>> bundles;
    for (const auto& raw : lines) {
      OscLine l = parse(raw);
      if (l.path != profile) continue;
      if (l.args.front() == "\"source\"") bundles.emplace_back();
      ASSERT_FALSE(bundles.empty()) << "a bundle must begin with source: " << raw;
      bundles.back().push_back(l);
    }
    ASSERT_GT(bundles.size(), 10u);
    int last_fseq = -1;
    std::set<std::string> ever_alive;
    size_t frames_with_touch = 0;
    for (const auto& b : bundles) {
      ASSERT_GE(b.size(), 3u);
      EXPECT_EQ(b[0].types, "ss");
      EXPECT_EQ(b[1].args.front(), "\"alive\"");
      EXPECT_EQ(b.back().args.front(), "\"fseq\"");
      EXPECT_EQ(b.back().types, "si");
      const int fseq = std::stoi(b.back().args.at(1));
      EXPECT_GT(fseq, last_fseq);
      last_fseq = fseq;
      std::set<std::string> alive(b[1].args.begin() + 1, b[1].args.end());
      ever_alive.insert(alive.begin(), alive.end());
      frames_with_touch += !alive.empty();
      size_t sets = 0;
      for (size_t m = 2; m + 1 < b.size(); ++m) {
        ++sets;
        EXPECT_EQ(b[m].args.front(), "\"set\"");
        EXPECT_EQ(b[m].types, profile == "/tuio/2Dcur" ? "sifffff" : "sifffffff");  // s x y X Y m; s x y z X Y Z m
        EXPECT_TRUE(alive.count(b[m].args.at(1))) << "set for an ID not in alive";
        for (size_t k = 2; k < (profile == "/tuio/2Dcur" ? 4u : 5u); ++k) {  // positions are 0..1
          const double v = std::stod(b[m].args.at(k));
          EXPECT_GE(v, 0.0);
          EXPECT_LE(v, 1.0);
        }
      }
      EXPECT_EQ(sets, alive.size());
    }
    // One drag, one ID: alive while down (about 0.6 s of frames), gone once it lifted.
    EXPECT_EQ(ever_alive.size(), 1u);
    EXPECT_GT(frames_with_touch, 10u);
    std::set<std::string> final_alive(bundles.back()[1].args.begin() + 1, bundles.back()[1].args.end());
    EXPECT_TRUE(final_alive.empty()) << "the ID must leave alive after the finger lifts";
  }
  // The events file has one down and one up, with the same ID.
  std::ifstream events(dir / "events.jsonl");
  int downs = 0, ups = 0;
  std::set<int> ids;
  for (std::string line; std::getline(events, line);) {
    const json e = json::parse(line);
    downs += e.at("phase") == "down";
    ups += e.at("phase") == "up";
    ids.insert(e.at("id").get<int>());
  }
  EXPECT_EQ(downs, 1);
  EXPECT_EQ(ups, 1);
  EXPECT_EQ(ids.size(), 1u);
}

TEST(SenseCommand, SendsTuio20FramesWhenAsked) {
  testing::TempDir dir;
  OscDump dump(dir / "osc.txt");
  TOUCHSHELL_REQUIRE_OSCDUMP(dump);
  auto run = sense_the_drag(dir, dump, {"--tuio-version", "2.0"});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  size_t frames = 0, pointers = 0, pointers_3d = 0;
  std::string open_frame;
  for (const auto& raw : dump.lines()) {
    const OscLine l = parse(raw);
    if (l.path == "/tuio2/frm") {
      EXPECT_EQ(l.types, "itis");
      ++frames;
    } else if (l.path == "/tuio2/ptr") {
      EXPECT_EQ(l.types, "iii" + std::string(11, 'f'));  // s tu c x y a shear radius press, 5 rates
      ++pointers;
    } else if (l.path == "/tuio2/p3d") {
      EXPECT_EQ(l.types, "iii" + std::string(7, 'f'));  // s tu c x y z, the axis (the normal), radius
      ++pointers_3d;
    } else if (l.path == "/tuio2/alv") {
      EXPECT_TRUE(l.types.find_first_not_of('i') == std::string::npos) << raw;
    }
  }
  EXPECT_GT(frames, 10u);
  EXPECT_GT(pointers, 10u);
  EXPECT_EQ(pointers, pointers_3d);
}

// A field problem at a desk: `touchshell record` on the sim board while the drag plays, then
// `touchshell sense` on the replay board it wrote, with the sim board's calibration. The
// recording's frames are all that sensing sees.
TEST(SenseCommand, SensesARecordingOnTheReplayBoardThatRecordWrote) {
  testing::TempDir dir;
  testing::write_file(dir / "drag.json", drag_scenario());
  const auto recording = dir / "recording";
  auto recorded = run_program({TOUCHSHELL_TOOL_PATH, "record", "--board", (testing::source_dir() / "board/sim").string(), "--out",
                               recording.string(), "--seconds", "2.6", "--lead-s", "1.0", "--scenario", (dir / "drag.json").string()});
  ASSERT_EQ(recorded.exit_code, 0) << recorded.err;
  EXPECT_NE(recorded.err.find("recorded into"), std::string::npos) << recorded.err;
  auto board = load_board(recording);
  ASSERT_TRUE(board) << board.error().message;
  EXPECT_FALSE(board->sim) << "the replay board has no simulator";
  ASSERT_EQ(board->cameras.size(), 4u);
  for (const auto& c : board->cameras) {
    EXPECT_EQ(c.backend, CameraBackend::replay);
    EXPECT_TRUE(std::filesystem::exists(recording / c.name / "frames.csv")) << c.name;
    EXPECT_EQ(std::filesystem::path(c.device), recording / c.name) << "resolved against the board's folder";
  }
  auto again = run_program({TOUCHSHELL_TOOL_PATH, "record", "--board", (testing::source_dir() / "board/sim").string(), "--out",
                            recording.string(), "--seconds", "1"});
  EXPECT_EQ(again.exit_code, 1);
  EXPECT_NE(again.err.find("exists and is not empty"), std::string::npos) << again.err;

  // Sensing stops before the recording loops back to its start.
  auto sensed = run_program({TOUCHSHELL_TOOL_PATH, "sense", "--board", recording.string(), "--calibration", true_calibration().string(),
                             "--seconds", "1.9", "--tuio", "127.0.0.1:9", "--events", (dir / "events.jsonl").string()});
  ASSERT_EQ(sensed.exit_code, 0) << sensed.err;
  std::ifstream events(dir / "events.jsonl");
  std::vector<json> downs, ups;
  for (std::string line; std::getline(events, line);) {
    const json e = json::parse(line);
    if (e.at("phase") == "down") downs.push_back(e);
    if (e.at("phase") == "up") ups.push_back(e);
  }
  ASSERT_EQ(downs.size(), 1u) << sensed.err;
  ASSERT_EQ(ups.size(), 1u);
  EXPECT_EQ(downs[0].at("id"), ups[0].at("id"));
  // The drag from the cheek to the nose: it lifts far from where it landed.
  const double du = ups[0].at("pro2")[0].get<double>() - downs[0].at("pro2")[0].get<double>();
  const double dv = ups[0].at("pro2")[1].get<double>() - downs[0].at("pro2")[1].get<double>();
  EXPECT_GT(std::hypot(du, dv), 50) << "projector pixels between the landing and the lift";

  auto scenario_on_replay = run_program({TOUCHSHELL_TOOL_PATH, "sense", "--board", recording.string(), "--calibration",
                                         true_calibration().string(), "--scenario", (dir / "drag.json").string()});
  EXPECT_EQ(scenario_on_replay.exit_code, 2);
  EXPECT_NE(scenario_on_replay.err.find("sim boards only"), std::string::npos) << scenario_on_replay.err;
}

TEST(SenseCommand, NeedsALookupTable) {
  testing::TempDir dir;
  auto run = run_program({TOUCHSHELL_TOOL_PATH, "sense", "--board", (testing::source_dir() / "board/sim").string(), "--calibration",
                          dir.path().string()});
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_NE(run.err.find("lut.bin"), std::string::npos) << run.err;
  EXPECT_NE(run.err.find("run touchshell calibrate"), std::string::npos) << run.err;
}

TEST(BenchSense, PrintsTheFrameSetTimeBothBaselinesAndTheirRatios) {
  auto run = run_program({TOUCHSHELL_TOOL_PATH, "bench", "sense", "--board", (testing::source_dir() / "board/sim").string(), "--runs", "20"});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const json out = json::parse(run.out);
  EXPECT_GT(out.at("frame_set_ms").at("median").get<double>(), 0);
  EXPECT_GT(out.at("baseline_opencv_ms").at("median").get<double>(), 0);
  EXPECT_NEAR(out.at("speedup").get<double>(),
              out.at("baseline_opencv_ms").at("median").get<double>() / out.at("frame_set_ms").at("median").get<double>(), 1e-9);
  // Both baselines a user would pick, in the same run: OpenCV's own threads as well.
  EXPECT_GT(out.at("baseline_opencv_threaded_ms").at("median").get<double>(), 0);
  EXPECT_GE(out.at("opencv_threads").get<int>(), 1);
  EXPECT_NEAR(out.at("speedup_over_threaded").get<double>(),
              out.at("baseline_opencv_threaded_ms").at("median").get<double>() / out.at("frame_set_ms").at("median").get<double>(), 1e-9);
  EXPECT_EQ(out.at("touches").get<int>(), 3);
  EXPECT_GE(out.at("hovers_rejected").get<int>(), 1);  // the hover, as one candidate or more
  // The frame sets of cameras out of step: by capture time within a millisecond when they
  // started together, a tenth of one when triggered (FrameSetTiming.* holds the figures).
  const json& sets = out.at("frame_sets");
  ASSERT_EQ(sets.size(), 3u) << sets.dump();
  EXPECT_EQ(sets[0].at("cameras"), "free running, started together");
  EXPECT_LE(sets[0].at("spread_by_capture_time_ms").at("median").get<double>(), 1.0);
  EXPECT_EQ(sets[2].at("cameras"), "triggered");
  EXPECT_LE(sets[2].at("spread_by_capture_time_ms").at("median").get<double>(), 0.1);
  EXPECT_EQ(sets[2].at("spread_by_capture_time_ms").at("sets").get<int>(), 600);
}

// The live pipeline on sim cameras that deliver 3 ms apart and up to 1 ms later again, free
// running from nearly the same phase: its frame sets, made by capture time, stay within the
// cameras' phases, whatever order the frames arrive in.
TEST(SenseCommand, CamerasOutOfStepAreSetByCaptureTime) {
  testing::TempDir dir;
  auto doc = sim_board_doc(dir);
  doc["sim"]["camera_timing"] = {{"phase_spread_ms", 0.5}, {"drift_ppm", 20}, {"delivery_skew_ms", 3}, {"delivery_jitter_ms", 1}};
  auto run = sense_on(dir, doc, "3");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(run.err, m, std::regex(R"((\d+) frame sets, .* set spread p50 ([0-9.]+) ms, p99 ([0-9.]+) ms)"))) << run.err;
  EXPECT_GE(std::stoi(m[1]), 20) << run.err;  // slow as the simulator renders here, but many
  // The phases: 0.5 ms, drifting 40 ppm apart (0.12 ms in 3 s). Measured: p50 0.58 ms, p99
  // 0.64 ms; by arrival, the sets would be as wide as the delivery skew lets them.
  EXPECT_LE(std::stod(m[2]), 0.8) << run.err;
  EXPECT_LE(std::stod(m[3]), 0.9) << run.err;
}

// The board's camera_trigger pulsing the sim cameras, as open_board_devices starts it for
// every program: sets within the sensors' trigger jitter, whatever their delivery.
TEST(SenseCommand, CamerasOnTheCameraTriggerMakeSetsWithinTheirJitter) {
  testing::TempDir dir;
  auto doc = sim_board_doc(dir);
  for (auto& c : doc["cameras"]) c["trigger"] = "external";
  doc["camera_trigger"] = {{"backend", "sim"}, {"pulse_us", 100}};
  doc["sim"]["camera_timing"] = {{"trigger_jitter_us", 20}, {"delivery_skew_ms", 3}, {"delivery_jitter_ms", 1}};
  auto run = sense_on(dir, doc, "2");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(run.err, m, std::regex(R"((\d+) frame sets, .* set spread p50 ([0-9.]+) ms, p99 ([0-9.]+) ms)"))) << run.err;
  EXPECT_GE(std::stoi(m[1]), 20) << run.err;
  // Two sensors' +-20 us at most: 0.04 ms (printed to a hundredth).
  EXPECT_LE(std::stod(m[2]), 0.04) << run.err;
  EXPECT_LE(std::stod(m[3]), 0.04) << run.err;

  // A pulse that does not fit in the frame period is the board's error, named.
  doc["camera_trigger"]["pulse_us"] = 20000;
  auto wide = sense_on(dir, doc, "1");
  EXPECT_NE(wide.exit_code, 0);
  EXPECT_NE(wide.err.find("camera_trigger.pulse_us: 20000 us does not fit in a frame period at 60 fps"), std::string::npos) << wide.err;
}

TEST(EvalTouch, NeedsASimBoardAndALookupTable) {
  testing::TempDir dir;
  auto run = run_program({TOUCHSHELL_TOOL_PATH, "eval", "touch", "--board", (testing::source_dir() / "board/sim").string(), "--calibration",
                          dir.path().string(), "--out", (dir / "out").string()});
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_NE(run.err.find("lut.bin"), std::string::npos) << run.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "out" / "eval.json"));
}

}  // namespace
}  // namespace touchshell
