#pragma once
// The scan's acceptance check, shared by the scan tests: evaluate a calibration folder
// against the simulator's truth and hold it to bounds.

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>

#include "test_support.h"

namespace touchshell {

// What the scan must show: at least `reliable_fraction` of the circles on the shell seen
// whole by two or more cameras reliably decoded, no wrong ID, and the dense surface within
// `mean_mm` at the mean and `p95_mm` at p95 of the true shell.
struct ScanBounds {
  double reliable_fraction, mean_mm, p95_mm;
};

// The calibration issue's bounds: >= 90 %, mean 0.3 mm, p95 1 mm.
inline constexpr ScanBounds kIssueScanBounds{0.9, 0.3, 1.0};

// Runs `touchshell eval calibration` on `dir` and checks its truth.json.
inline void expect_scan_within(const std::string& board, const std::filesystem::path& dir, const ScanBounds& bounds) {
  auto eval = testing::run_program({TOUCHSHELL_TOOL_PATH, "eval", "calibration", "--board", board, "--calibration", dir.string()});
  ASSERT_EQ(eval.exit_code, 0) << eval.err;
  const nlohmann::json truth = nlohmann::json::parse(testing::read_file(dir / "truth.json"));
  const auto& t = truth.at("scan");
  const double seen = t.at("circles_on_shell_seen_by_2").get<double>();
  ASSERT_GT(seen, 0) << eval.out;
  EXPECT_GE(t.at("circles_reliable_of_those").get<double>() / seen, bounds.reliable_fraction) << eval.out;
  EXPECT_EQ(t.at("wrong_ids").get<int>(), 0) << eval.out;
  EXPECT_LE(truth.at("surface_mm").at("mean").get<double>(), bounds.mean_mm) << eval.out;
  EXPECT_LE(truth.at("surface_mm").at("p95").get<double>(), bounds.p95_mm) << eval.out;
}

}  // namespace touchshell
