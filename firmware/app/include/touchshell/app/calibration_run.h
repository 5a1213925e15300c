#pragma once
// How the daemon calibrates, on every board alike: `touchshell calibrate` in a child process
// on the board's own devices (a crash or a hang there leaves the daemon and its watchdog
// alive), cancelled within a second when the daemon stops, and its result stored. This code
// never sees the simulator: the board file names the devices, and the child opens them
// (tests/layers/check_truth_isolation.cmake checks that it includes no simulator header).

#include <atomic>
#include <filesystem>
#include <functional>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "touchshell/core/result.h"
#include "touchshell/store/store.h"

namespace touchshell::app {

struct CalibrationRequest {
  std::filesystem::path tool;        // the touchshell program (find_tool())
  std::filesystem::path board_file;
  std::filesystem::path out;         // a new folder for the calibration's files
  std::string shell;
  // A folder with cameras.json whose camera calibration is kept (the button's recalibration:
  // cameras do not move when a shell is swapped or bumped); empty: calibrate the cameras too.
  std::filesystem::path cameras;
  // With no `cameras`: calibrate them live, someone holding a checkerboard in front of them
  // (the guided capture), its live view written to `live_view` as it goes.
  bool live_cameras = false;
  std::filesystem::path live_view;
};

// Runs the calibration into `out`, passing its progress lines to `progress`; then stores
// its lookup table and activates it if it passed its gates. A failure keeps `out` for a
// look and leaves the active calibration as it was. When `cancel` turns true the child is
// stopped (SIGTERM, SIGKILL a second later), `out` is removed, and the error says
// "cancelled". Blocks; run it off the main loop.
Status calibrate_into_store(const CalibrationRequest& request, store::Store& store, const std::function<void(const std::string&)>& progress,
                            const std::atomic<bool>* cancel = nullptr);

// The camera calibration a recalibration keeps: the shell's active calibration's cameras,
// else the newest calibration's of any shell (cameras do not move with the shell), else a
// technician's `touchshell calibrate cameras --out <state>/cameras`. nullopt: none.
std::optional<std::filesystem::path> stored_camera_calibration(store::Store& store, const std::string& shell,
                                                               const std::filesystem::path& state);

// How many calibrations a shell keeps besides its active one (to roll back to or accept),
// and how many folders of runs with no record (failed ones: their pictures say why).
inline constexpr int kKeptCalibrations = 3;
inline constexpr int kKeptUnrecordedRuns = 2;

// After a calibration run, passed or not: the store deletes the shell's calibrations past
// kKeptCalibrations (and their blobs), and `calibrations_folder` loses the folders no
// calibration record names, but the kKeptUnrecordedRuns newest. Nothing outside that
// folder is removed. Returns the folders removed; a failure to remove one is logged.
std::vector<std::filesystem::path> prune_calibrations(store::Store& store, const std::string& shell,
                                                      const std::filesystem::path& calibrations_folder);

// Which of `folders` to remove: those not in `recorded`, but the `keep` last written of
// them. Pure.
struct WrittenFolder {
  std::filesystem::path path;
  std::filesystem::file_time_type written;
};
std::vector<std::filesystem::path> unrecorded_folders_to_remove(std::vector<WrittenFolder> folders,
                                                                const std::set<std::filesystem::path>& recorded, int keep);

// One progress line of `touchshell calibrate` ("[ 12.3 s]  42% decoding camera 2"): the
// percent of the whole job and the step. nullopt for any other line. Pure.
struct CalibrationProgressLine {
  double percent = 0;
  std::string step;
};
std::optional<CalibrationProgressLine> parse_calibration_progress(const std::string& line);

// The touchshell tool beside the daemon (installed) or in the build tree.
std::filesystem::path find_tool();

}  // namespace touchshell::app
