#pragma once
// Each subcommand group registers itself on the CLI11 app and returns its exit code through
// the callback's `result`.

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <algorithm>
#include <vector>

namespace touchshell::cli {

inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;  // the command ran and found a problem
inline constexpr int kExitUsage = 2;    // bad flags or arguments

// A command's steps end at the first failure, with its message (which names the file or
// device) on stderr: `if (print_if_failed(board)) return kExitFailure;`. True when `result`
// (a Result or a Status) failed.
template <class R>
bool print_if_failed(const R& result) {
  if (result) return false;
  fmt::print(stderr, "{}\n", result.error().message);
  return true;
}

// The median of timings (the upper middle for an even count); not empty.
inline double median_of(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

void add_board_commands(CLI::App& app, int& result);
void add_cameras_commands(CLI::App& app, int& result);  // cameras list
void add_mesh_commands(CLI::App& app, int& result);
void add_sim_commands(CLI::App& app, int& result);
void add_calibrate_commands(CLI::App& app, int& result);  // calibrate ..., and eval calibration
void add_eval_calibration_command(CLI::App& app, int& result);
void add_lut_commands(CLI::App& app, int& result);  // lut info|export, export
void add_render_commands(CLI::App& app, int& result);  // render snapshot, bench render (after add_sense_commands)
void add_landmark_commands(CLI::App& app, int& result);  // content landmarks (after add_render_commands)
void add_sense_commands(CLI::App& app, int& result);
void add_patient_commands(CLI::App& app, int& result);  // patient say|regions|demo|exam
void add_patient_exam_command(CLI::App& patient, int& result);  // patient exam, under the patient group
void add_record_commands(CLI::App& app, int& result);  // record
void add_case_commands(CLI::App& app, int& result);    // case check|list
void add_store_commands(CLI::App& app, int& result);    // store check|stress  // eval touch, bench sense (after add_calibrate_commands)

}  // namespace touchshell::cli
