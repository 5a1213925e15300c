// The touchshell tool as a user runs it.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "test_support.h"

namespace touchshell {
namespace {

using testing::run_program;

TEST(BoardCheck, PassesOnTheSimBoard) {
  auto result = run_program({TOUCHSHELL_TOOL_PATH, "board", "check",
                             (testing::source_dir() / "board/sim/board.json").string()});
  EXPECT_EQ(result.exit_code, 0) << result.err;
  EXPECT_NE(result.out.find("ok: board 'sim'"), std::string::npos) << result.out;
  EXPECT_NE(result.out.find("camera cam3: sim - 640x480 @ 60 fps"), std::string::npos) << result.out;
}

TEST(BoardCheck, FailsOnABrokenCopyWithTheFieldNamed) {
  testing::TempDir dir;
  auto doc = nlohmann::json::parse(testing::read_file(testing::source_dir() / "board/sim/board.json"));
  doc["gpio"][0]["line"] = -3;
  testing::write_file(dir / "board.json", doc.dump());
  auto result = run_program({TOUCHSHELL_TOOL_PATH, "board", "check", (dir / "board.json").string()});
  EXPECT_EQ(result.exit_code, 1);
  EXPECT_NE(result.err.find("board.json: gpio[0].line: -3 is out of range"), std::string::npos) << result.err;
}

TEST(BoardCheck, MissingArgumentIsAUsageError) {
  auto result = run_program({TOUCHSHELL_TOOL_PATH, "board", "check"});
  EXPECT_EQ(result.exit_code, 2);
  EXPECT_NE(result.err.find("PATH"), std::string::npos) << result.err;
}

TEST(CamerasList, SaysPlainlyWhatTheMachineHasAlsoWhenItHasNoCamera) {
  auto result = run_program({TOUCHSHELL_TOOL_PATH, "cameras", "list"});
  EXPECT_EQ(result.exit_code, 0) << result.err;
  EXPECT_NE(result.out.find("V4L2 (a board camera with \"backend\": \"v4l2\""), std::string::npos) << result.out;
  EXPECT_NE(result.out.find("libcamera (a board camera with \"backend\": \"libcamera\""), std::string::npos) << result.out;
  // This machine's cameras, or the sentence that says there are none.
  const bool v4l2_listed = result.out.find("\n  /dev/video") != std::string::npos || result.out.find("no V4L2 video nodes (/dev/video*)") != std::string::npos;
  EXPECT_TRUE(v4l2_listed) << result.out;
  const bool libcamera_listed = result.out.find("libcamera finds no cameras on this machine") != std::string::npos ||
                                result.out.find("': model ") != std::string::npos;
  EXPECT_TRUE(libcamera_listed) << result.out;
}

TEST(CamerasList, NamesANodeItCannotReadWithItsStableLink) {
  testing::TempDir dev;
  testing::write_file(dev / "video2", "");  // a file, not a device
  testing::write_file(dev / "video10", "");
  std::filesystem::create_directories(dev / "v4l/by-path");
  std::filesystem::create_symlink("../../video2", dev / "v4l/by-path/platform-xhci-hcd.0-usb-0:1:1.0-video-index0");
  auto result = run_program({TOUCHSHELL_TOOL_PATH, "cameras", "list", "--dev", dev.path().string()});
  EXPECT_EQ(result.exit_code, 0) << result.err;
  const size_t two = result.out.find((dev / "video2").string() + ": cannot open");
  const size_t ten = result.out.find((dev / "video10").string() + ": cannot open");
  ASSERT_NE(two, std::string::npos) << result.out;
  ASSERT_NE(ten, std::string::npos) << result.out;
  EXPECT_LT(two, ten);  // in number order
  EXPECT_NE(result.out.find("    link " + (dev / "v4l/by-path/platform-xhci-hcd.0-usb-0:1:1.0-video-index0").string()), std::string::npos)
      << result.out;
}

TEST(MeshInfo, PrintsCountsOfSuzanne) {
  TOUCHSHELL_REQUIRE_SHARED_MESH(path, "suzanne.obj");
  auto result = run_program({TOUCHSHELL_TOOL_PATH, "mesh", "info", path.string()});
  EXPECT_EQ(result.exit_code, 0) << result.err;
  EXPECT_NE(result.out.find("507 vertices"), std::string::npos) << result.out;
  EXPECT_NE(result.out.find("0 inconsistently wound"), std::string::npos) << result.out;
}

TEST(MeshConvert, WritesAPlyThatReadsBack) {
  TOUCHSHELL_REQUIRE_SHARED_MESH(path, "suzanne.obj");
  testing::TempDir dir;
  auto convert = run_program({TOUCHSHELL_TOOL_PATH, "mesh", "convert", path.string(), (dir / "s.ply").string()});
  ASSERT_EQ(convert.exit_code, 0) << convert.err;
  auto info = run_program({TOUCHSHELL_TOOL_PATH, "mesh", "info", (dir / "s.ply").string()});
  EXPECT_EQ(info.exit_code, 0) << info.err;
  EXPECT_NE(info.out.find("507 vertices"), std::string::npos) << info.out;
}

TEST(CaseCheck, EveryShippedCasePasses) {
  std::vector<std::string> args = {TOUCHSHELL_TOOL_PATH, "case", "check"};
  for (const char* name : {"left_mca", "right_mca", "brainstem", "bells_palsy", "hypoglycaemia", "worsening"}) {
    args.push_back((testing::source_dir() / "cases" / (std::string(name) + ".json")).string());
  }
  auto result = run_program(args);
  EXPECT_EQ(result.exit_code, 0) << result.err;
  EXPECT_NE(result.out.find("worsening.json: ok: \"Worsening"), std::string::npos) << result.out;
}

TEST(CaseCheck, ABadFieldFailsWithItsNameAndPath) {
  testing::TempDir dir;
  auto doc = nlohmann::json::parse(testing::read_file(testing::source_dir() / "cases/worsening.json"));
  doc["steps"][2]["findings"]["facial_palsy"] = 4;
  testing::write_file(dir / "worse.json", doc.dump());
  auto result = run_program({TOUCHSHELL_TOOL_PATH, "case", "check", (dir / "worse.json").string()});
  EXPECT_EQ(result.exit_code, 1);
  EXPECT_NE(result.err.find("worse.json: steps[2].findings.facial_palsy: facial_palsy is 4; it goes from 0 to 3"), std::string::npos) << result.err;
}

TEST(Touchshell, HelpListsTheCommands) {
  auto result = run_program({TOUCHSHELL_TOOL_PATH, "--help"});
  EXPECT_EQ(result.exit_code, 0);
  EXPECT_NE(result.out.find("board"), std::string::npos);
  EXPECT_NE(result.out.find("mesh"), std::string::npos);
}

TEST(PatientSay, WritesTheLineAndDysarthriaIsLonger) {
  testing::TempDir dir;
  auto normal = run_program({TOUCHSHELL_TOOL_PATH, "patient", "say", "--line", "greeting", "--out", (dir / "a").string()});
  ASSERT_EQ(normal.exit_code, 0) << normal.err;
  auto slurred = run_program({TOUCHSHELL_TOOL_PATH, "patient", "say", "--line", "greeting", "--dysarthria", "2", "--out", (dir / "b").string()});
  ASSERT_EQ(slurred.exit_code, 0) << slurred.err;
  const auto a = nlohmann::json::parse(normal.out), b = nlohmann::json::parse(slurred.out);
  EXPECT_GT(b.at("seconds").get<double>(), a.at("seconds").get<double>());
  EXPECT_TRUE(std::filesystem::exists(a.at("file").get<std::string>()));
  auto bad = run_program({TOUCHSHELL_TOOL_PATH, "patient", "say", "--line", "weather", "--out", (dir / "c").string()});
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.err.find("--line weather"), std::string::npos) << bad.err;
  auto range = run_program({TOUCHSHELL_TOOL_PATH, "patient", "say", "--line", "pain", "--dysarthria", "3", "--out", (dir / "d").string()});
  EXPECT_EQ(range.exit_code, 2);  // a flag out of its range is a usage error
}

}  // namespace
}  // namespace touchshell
