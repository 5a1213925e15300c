// touchshell record: what a board's cameras see, to disk, as a recording that a `replay`
// board plays back. On a box this is how a field problem reaches a desk; on a sim board it
// makes recordings of scenarios for tests.
#include <fmt/format.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <fstream>
#include <mutex>
#include <thread>

#include <nlohmann/json.hpp>

#include "board_devices.h"
#include "commands.h"
#include "touchshell/core/board.h"
#include "touchshell/devices/ir_mode.h"
#include "touchshell/hw/replay_camera.h"
#include "touchshell/sim/rig.h"
#include "touchshell/sim/scenario.h"

namespace touchshell::cli {
namespace {

struct RecordOptions {
  std::string board, out, scenario;
  double seconds = 5;
  double lead_s = 2;
};

std::atomic<bool> g_stop_recording{false};

// The replay board for a recording of `source`: the same name, cameras and sensing (so that
// the source board's calibrations load on it), its cameras replaying `<name>/` beside it, an
// offscreen projector, no GPIO, its own store. Pure.
nlohmann::json replay_board_json(const nlohmann::json& source, const std::string& description) {
  nlohmann::json board = source;
  board.erase("sim");
  board["description"] = description;
  for (auto& camera : board.at("cameras")) {
    camera["backend"] = "replay";
    camera["device"] = camera.at("name");
  }
  for (auto& projector : board.at("projectors")) {
    projector["backend"] = "offscreen";
    projector.erase("device");
    projector.erase("connector");
  }
  board.erase("gpio");
  // The shells stay (their calibrations are the source board's); the rig's shells do not.
  if (board.contains("shells")) {
    for (auto& shell : board["shells"]) shell.erase("sim_shell");
  }
  board["audio"] = {{"backend", "wav"}, {"device", "state/audio"}};
  board["storage"] = {{"directory", "state"}};
  return board;
}

int record(const RecordOptions& o) {
  auto board = load_board(o.board);
  if (print_if_failed(board)) return kExitFailure;
  if (!board->sim && !o.scenario.empty()) {
    fmt::print(stderr, "{}: --scenario plays on sim boards only\n", o.board);
    return kExitUsage;
  }
  nlohmann::json source;
  try {
    std::ifstream in(board->source_file);
    source = nlohmann::json::parse(in);
  } catch (const std::exception& e) {
    fmt::print(stderr, "{}: {}\n", board->source_file.string(), e.what());
    return kExitFailure;
  }
  // Every camera's folder first, so that a wrong --out fails before anything runs.
  std::vector<hw::FrameRecorder> recorders;
  for (const auto& c : board->cameras) {
    auto recorder = hw::FrameRecorder::create(std::filesystem::path(o.out) / c.name);
    if (print_if_failed(recorder)) return kExitFailure;
    recorders.push_back(std::move(*recorder));
  }
  SteadyClock clock;
  auto opened = open_capture_devices(*board, clock);
  if (print_if_failed(opened)) return kExitFailure;
  DeviceSet* devices = opened->devices.get();
  sim::Rig* rig = opened->rig;
  const Nanoseconds start = clock.now();
  if (!o.scenario.empty()) {
    auto scenario = sim::load_scenario(o.scenario);
    if (print_if_failed(scenario)) return kExitFailure;
    // The lead gives sensing a background to learn before the first finger.
    if (auto s = rig->set_scenario(*scenario, start + static_cast<Nanoseconds>(o.lead_s * 1e9)); !s) {
      fmt::print(stderr, "{}: {}\n", o.scenario, s.error().message);
      return kExitFailure;
    }
  }
  const Nanoseconds end = start + static_cast<Nanoseconds>(o.seconds * 1e9);
  std::signal(SIGINT, [](int) { g_stop_recording = true; });
  std::signal(SIGTERM, [](int) { g_stop_recording = true; });
  const std::vector<CameraSource*> cameras = devices->camera_sources();
  std::mutex errors_mutex;
  std::vector<std::string> errors;
  std::vector<std::thread> threads;
  for (size_t i = 0; i < cameras.size(); ++i) {
    threads.emplace_back([&, i] {
      CameraSource& camera = *cameras[i];
      const auto note = [&](const std::string& e) {
        std::lock_guard lock(errors_mutex);
        if (errors.size() < 20) errors.push_back(e);
      };
      if (auto s = camera.start(); !s) {
        note(s.error().message);
        return;
      }
      while (!g_stop_recording) {
        auto frame = camera.next_frame();
        if (!frame) {
          note(frame.error().message);
          if (rig) break;  // the rig's errors do not go away
          continue;
        }
        if (frame->timestamp >= end) break;
        if (auto s = recorders[i].write(*frame); !s) {
          note(s.error().message);
          break;
        }
      }
      camera.stop();
    });
  }
  // Progress once a second.
  Nanoseconds shown = start;
  while (!g_stop_recording && clock.now() < end) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    if (clock.now() - shown >= kNanosecondsPerSecond) {
      shown = clock.now();
      size_t frames = 0;
      for (const auto& r : recorders) frames += r.frames();
      fmt::print(stderr, "recording: {:.0f} of {:.0f} s, {} frames\n", static_cast<double>(clock.now() - start) / 1e9, o.seconds, frames);
    }
  }
  g_stop_recording = true;
  for (auto& t : threads) t.join();
  (void)set_ir_mode(devices->gpio_lines(), false);  // safe levels
  const auto replay = replay_board_json(source, fmt::format("A recording of '{}' ({}), {:.1f} s", board->name, board->source_file.string(), o.seconds));
  {
    std::ofstream out(std::filesystem::path(o.out) / "board.json");
    out << replay.dump(2) << "\n";
    if (!out) {
      fmt::print(stderr, "{}: cannot write\n", (std::filesystem::path(o.out) / "board.json").string());
      return kExitFailure;
    }
  }
  for (const auto& e : errors) fmt::print(stderr, "{}\n", e);
  for (size_t i = 0; i < cameras.size(); ++i) fmt::print(stderr, "camera {}: {} frames\n", cameras[i]->name(), recorders[i].frames());
  fmt::print(stderr, "recorded into {}; replay it with: touchshell sense --board {} --calibration CALIBRATION\n", o.out, o.out);
  for (const auto& r : recorders) {
    if (r.frames() == 0) return kExitFailure;
  }
  return errors.empty() || !rig ? kExitOk : kExitFailure;
}

}  // namespace

void add_record_commands(CLI::App& app, int& result) {
  auto o = std::make_shared<RecordOptions>();
  CLI::App* rec = app.add_subcommand(
      "record", "Record what a board's cameras see (IR lights on) into a folder, with a replay board beside the frames; "
                "`touchshell sense --board FOLDER` plays it back");
  rec->add_option("--board", o->board, "the board whose cameras to record")->required();
  rec->add_option("--out", o->out, "a new folder for the recording")->required();
  rec->add_option("--seconds", o->seconds, "how long")->capture_default_str()->check(CLI::Range(0.1, 3600.0));
  rec->add_option("--scenario", o->scenario, "sim boards: fingers to play (docs/scenario.md)");
  rec->add_option("--lead-s", o->lead_s, "sim boards: seconds before the scenario starts (sensing learns the background meanwhile)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 600.0));
  rec->callback([o, &result] { result = record(*o); });
}

}  // namespace touchshell::cli
