#pragma once
// The stages of `touchshell calibrate`, shared by the one command and its subcommands, and
// the helpers they have in common. None of them knows which backend the board's devices are
// (board_devices.h opens them): a sim board and a real one take the same path.

#include <chrono>
#include <filesystem>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "touchshell/calib/camera_capture.h"
#include "touchshell/core/board.h"

namespace touchshell::cli {

struct CameraOptions {
  std::string board;
  std::string images;
  std::string out;
  std::vector<int> squares;
  double square_mm = 0;
  std::string pattern = "checkerboard";  // or "charuco"
  double marker_mm = 0;                  // charuco: the side of a marker
  std::string dictionary{kDefaultArucoDictionary};  // charuco: OpenCV's predefined dictionary
  bool live = false;            // the guided capture: someone moves the board (calibrate_live.cpp)
  std::string live_view;        // with live: the live view written here after every frame set
  double live_timeout_s = 600;  // with live: not done by then fails, with the reasons
  // With live, on a board without a jig (a person held the board, the shell is off): the
  // time given to put the shell back before what follows (the one command's scan).
  double shell_back_s = 0;
};

struct ScanOptions {
  std::string board;         // needed unless the frames come from a folder
  std::string dir;           // the calibration folder (cameras.json in, the scan's files out)
  std::string strategy = "circles";
  std::string shell;         // the board's shell profile (its rig shell on a sim board); empty: the first
  std::string save_capture;  // also write every frame the scan used here
  std::string from_capture;  // decode this folder's frames instead of capturing (no devices)
  std::string opencv_capture;      // decode a capture in OpenCV's GrayCodePattern layout
  std::vector<int> projector_size;  // with opencv_capture and no board: W,H
};

int calibrate_cameras(const CameraOptions& o);
// The board the person holds or photographed: from --squares (with --pattern, --marker-mm,
// --dictionary), else the board file's calibration_target; squares_x 0 when neither says
// (a jig then says). An error names the flag or field that is wrong.
Result<CheckerboardSpec> calibration_board_of(const CameraOptions& o, const Board* board);
// The live, guided capture on the board's cameras: the kept views, or an error with the
// gates that did not pass. `spec` from calibration_board_of, else the board's jig. Adds "live"
// to `report`.
Result<std::vector<calib::CameraObservations>> capture_cameras_live(const Board& board, const CameraOptions& o, CheckerboardSpec& spec,
                                                                    nlohmann::json& report);
int calibrate_scan(const ScanOptions& o);
int calibrate_lut(const std::string& board_path, const std::string& dir_name);

// Progress on the terminal: step, percent, elapsed (the daemon parses these lines).
calib::ProgressFn terminal_progress();
double seconds_since(std::chrono::steady_clock::time_point t);
nlohmann::json read_json_or_empty(const std::filesystem::path& file);
// A stage run again replaces its own failures (they start with its names) and keeps the
// others' in the report.
std::vector<std::string> failures_of_other_stages(const nlohmann::json& report, std::initializer_list<std::string_view> stage);

}  // namespace touchshell::cli
