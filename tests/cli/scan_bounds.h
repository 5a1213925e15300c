#pragma once
// The scan's acceptance check, shared by the scan tests: evaluate a calibration folder
// against the simulator's truth and hold it to bounds.

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>

#include "test_support.h"

namespace touchshell {

struct ScanBounds {
  const char* board;             // a folder under board/
  double min_reliable_fraction;  // of the circles on the shell seen by two or more cameras
  double max_mean_mm, max_p95_mm;
};
inline void PrintTo(const ScanBounds& b, std::ostream* os) { *os << b.board; }

// The calibration issue's bounds: >= 90 % reliable, mean <= 0.3 mm, p95 <= 1 mm (and, always,
// no wrong ID).
inline constexpr double kIssueReliableFraction = 0.9, kIssueMeanMm = 0.3, kIssueP95Mm = 1.0;

// Runs `touchshell eval calibration` on `dir` and checks its truth.json.
inline void expect_scan_within(const std::string& board, const std::filesystem::path& dir, double min_reliable_fraction,
                               double max_mean_mm, double max_p95_mm) {
  auto eval = testing::run_program({TOUCHSHELL_TOOL_PATH, "eval", "calibration", "--board", board, "--calibration", dir.string()});
  ASSERT_EQ(eval.exit_code, 0) << eval.err;
  const nlohmann::json truth = nlohmann::json::parse(testing::read_file(dir / "truth.json"));
  const auto& t = truth.at("scan");
  const double seen = t.at("circles_on_shell_seen_by_2").get<double>();
  ASSERT_GT(seen, 0) << eval.out;
  EXPECT_GE(t.at("circles_reliable_of_those").get<double>() / seen, min_reliable_fraction) << eval.out;
  EXPECT_EQ(t.at("wrong_ids").get<int>(), 0) << eval.out;
  EXPECT_LE(truth.at("surface_mm").at("mean").get<double>(), max_mean_mm) << eval.out;
  EXPECT_LE(truth.at("surface_mm").at("p95").get<double>(), max_p95_mm) << eval.out;
}

}  // namespace touchshell
