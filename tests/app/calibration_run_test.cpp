// What a calibration run leaves behind: the store and the calibrations folder keep the last
// few calibrations and failed runs, and nothing outside that folder is removed.
#include "touchshell/app/calibration_run.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "test_support.h"

namespace touchshell::app {
namespace {

using Clock = std::filesystem::file_time_type::clock;

TEST(CalibrationFolders, TheUnrecordedOnesGoButTheNewest) {
  const auto t0 = Clock::now();
  const std::vector<WrittenFolder> folders{{"c/1", t0}, {"c/2", t0 + std::chrono::seconds(1)}, {"c/3", t0 + std::chrono::seconds(2)},
                                           {"c/4", t0 + std::chrono::seconds(3)}, {"c/5", t0 + std::chrono::seconds(4)}};
  using Paths = std::vector<std::filesystem::path>;
  EXPECT_EQ(unrecorded_folders_to_remove(folders, {"c/5", "c/1"}, 2), (Paths{"c/2"}));  // 4 and 3 are the newest unrecorded
  EXPECT_EQ(unrecorded_folders_to_remove(folders, {}, 0), (Paths{"c/5", "c/4", "c/3", "c/2", "c/1"}));
  EXPECT_TRUE(unrecorded_folders_to_remove(folders, {}, 9).empty());
  EXPECT_TRUE(unrecorded_folders_to_remove({}, {}, 2).empty());
}

TEST(CalibrationFolders, AfterManyRunsTheStoreAndTheFolderHoldTheLastFew) {
  testing::TempDir dir;
  auto opened = store::Store::open(dir / "state");
  ASSERT_TRUE(opened) << opened.error().message;
  store::Store& store = **opened;
  const std::filesystem::path calibrations = dir / "state" / "calibrations";
  const auto t0 = Clock::now() - std::chrono::hours(1);
  std::vector<std::filesystem::path> passed, failed;
  for (int i = 0; i < 12; ++i) {
    const auto folder = calibrations / fmt::format("{}", 1000 + i);
    std::filesystem::create_directories(folder / "pictures");
    testing::write_file(folder / "lut.bin", fmt::format("table {}", i));
    testing::write_file(folder / "pictures" / "decoded_cam0.png", "png");
    std::filesystem::last_write_time(folder, t0 + std::chrono::seconds(i));
    if (i % 3 == 2) {  // every third run failed its gates: no record
      failed.push_back(folder);
      continue;
    }
    auto hash = store.put_blob_file(folder / "lut.bin");
    ASSERT_TRUE(hash) << hash.error().message;
    const int64_t id = *store.add_calibration("human", *hash, folder.string(), {{"ok", true}}, 100 + i);
    ASSERT_TRUE(store.activate_calibration(id));
    passed.push_back(folder);
  }
  // Another shell's calibration (whose cameras a recalibration may keep), and a folder
  // outside: neither is touched.
  const auto cartoon = calibrations / "cartoon";
  std::filesystem::create_directories(cartoon);
  testing::write_file(cartoon / "lut.bin", "cartoon table");
  std::filesystem::last_write_time(cartoon, t0 - std::chrono::hours(1));
  ASSERT_TRUE(store.activate_calibration(*store.add_calibration("cartoon", *store.put_blob_file(cartoon / "lut.bin"), cartoon.string(), {}, 1)));
  const auto outside = dir / "state" / "cameras";
  std::filesystem::create_directories(outside);

  const auto removed = prune_calibrations(store, "human", calibrations);
  EXPECT_EQ(removed.size(), passed.size() - 1 - kKeptCalibrations + failed.size() - kKeptUnrecordedRuns);
  std::vector<std::string> left;
  for (const auto& e : std::filesystem::directory_iterator(calibrations)) left.push_back(e.path().filename().string());
  std::sort(left.begin(), left.end());
  // Passed: 1000 1001 1003 1004 1006 1007 1009 1010 (1010 active); failed: 1002 1005 1008 1011.
  EXPECT_EQ(left, (std::vector<std::string>{"1006", "1007", "1008", "1009", "1010", "1011", "cartoon"}));
  EXPECT_TRUE(std::filesystem::exists(outside));
  EXPECT_EQ(store.calibrations("human")->size(), static_cast<size_t>(1 + kKeptCalibrations));
  EXPECT_EQ((*store.active_calibration("human"))->folder, passed.back().string());
  const auto kept = *store.calibrations("human");
  for (const auto& c : kept) EXPECT_TRUE(store.check_blob(c.lut_hash)) << c.folder;
  EXPECT_TRUE(store.check_blob((*store.active_calibration("cartoon"))->lut_hash));
  size_t blobs = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir / "state" / "blobs")) blobs += e.is_regular_file() ? 1 : 0;
  EXPECT_EQ(blobs, static_cast<size_t>(1 + kKeptCalibrations + 1));
  EXPECT_TRUE(prune_calibrations(store, "human", calibrations).empty());  // nothing more the second time
}

}  // namespace
}  // namespace touchshell::app
