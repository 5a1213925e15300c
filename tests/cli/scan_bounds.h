#pragma once
// The scan's acceptance check, shared by the scan tests: evaluate a calibration folder
// against the simulator's truth and hold it to the calibration issue's bounds.

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>

#include "test_support.h"

namespace touchshell {

// >= 90 % of the circles on the shell seen whole by two or more cameras reliably decoded,
// no wrong ID, and the dense surface within mean 0.3 mm, p95 1 mm of the true shell.
inline constexpr double kIssueReliableFraction = 0.9, kIssueMeanMm = 0.3, kIssueP95Mm = 1.0;

// Runs `touchshell eval calibration` on `dir` and checks its truth.json.
inline void expect_scan_within_issue_bounds(const std::string& board, const std::filesystem::path& dir) {
  auto eval = testing::run_program({TOUCHSHELL_TOOL_PATH, "eval", "calibration", "--board", board, "--calibration", dir.string()});
  ASSERT_EQ(eval.exit_code, 0) << eval.err;
  const nlohmann::json truth = nlohmann::json::parse(testing::read_file(dir / "truth.json"));
  const auto& t = truth.at("scan");
  const double seen = t.at("circles_on_shell_seen_by_2").get<double>();
  ASSERT_GT(seen, 0) << eval.out;
  EXPECT_GE(t.at("circles_reliable_of_those").get<double>() / seen, kIssueReliableFraction) << eval.out;
  EXPECT_EQ(t.at("wrong_ids").get<int>(), 0) << eval.out;
  EXPECT_LE(truth.at("surface_mm").at("mean").get<double>(), kIssueMeanMm) << eval.out;
  EXPECT_LE(truth.at("surface_mm").at("p95").get<double>(), kIssueP95Mm) << eval.out;
}

}  // namespace touchshell
