// The appliance's store: migrations, calibrations and their one active per shell, blobs,
// sessions and events, settings, accuracy runs; and the power-loss test: the writer killed
// with SIGKILL at 50 random points, the store whole and consistent every time.
#include "touchshell/store/store.h"

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sqlite3.h>

#include <chrono>
#include <fstream>
#include <random>
#include <thread>

#include "test_support.h"

namespace touchshell::store {
namespace {

std::unique_ptr<Store> open_store(const std::filesystem::path& dir) {
  auto s = Store::open(dir);
  if (!s) throw std::runtime_error(s.error().message);
  return std::move(*s);
}

TEST(Store, CreatesAndMigratesAndRefusesANewerSchema) {
  testing::TempDir dir;
  EXPECT_EQ(open_store(dir.path())->schema_version(), kSchemaVersion);
  EXPECT_EQ(open_store(dir.path())->schema_version(), kSchemaVersion);  // reopening changes nothing
  EXPECT_EQ(*open_store(dir.path())->integrity_check(), "ok");
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open((dir / "touchshell.db").c_str(), &db), SQLITE_OK);
  sqlite3_exec(db, "PRAGMA user_version = 99", nullptr, nullptr, nullptr);
  sqlite3_close(db);
  auto newer = Store::open(dir.path());
  ASSERT_FALSE(newer);
  EXPECT_NE(newer.error().message.find("newer than this build"), std::string::npos) << newer.error().message;
}

TEST(Store, OneActiveCalibrationPerShellSwitchedAndRolledBack) {
  testing::TempDir dir;
  auto s = open_store(dir.path());
  const std::string a = *s->put_blob("table a"), b = *s->put_blob("table b");
  EXPECT_FALSE(s->add_calibration("human", std::string(64, '0'), "x", {}, 1));  // its table is not stored
  const int64_t first = *s->add_calibration("human", a, "cal/1", {{"rms_px", 0.2}}, 100);
  EXPECT_FALSE(s->active_calibration("human")->has_value());  // a candidate is not active
  ASSERT_TRUE(s->activate_calibration(first));
  const int64_t second = *s->add_calibration("human", b, "cal/2", {{"rms_px", 0.3}}, 200);
  const int64_t other = *s->add_calibration("cartoon", a, "cal/3", {}, 150);
  ASSERT_TRUE(s->activate_calibration(second));
  ASSERT_TRUE(s->activate_calibration(other));
  auto active = s->active_calibration("human");
  ASSERT_TRUE(active && *active);
  EXPECT_EQ((*active)->id, second);
  EXPECT_EQ((*active)->metrics.at("rms_px"), 0.3);
  const auto history = *s->calibrations("human");
  ASSERT_EQ(history.size(), 2u);
  EXPECT_EQ(history[0].status, CalibrationStatus::active);
  EXPECT_EQ(history[1].status, CalibrationStatus::retired);
  EXPECT_EQ((*s->active_calibration("cartoon"))->id, other);  // another shell's is its own
  ASSERT_TRUE(s->roll_back("human"));
  EXPECT_EQ((*s->active_calibration("human"))->id, first);
  EXPECT_FALSE(s->roll_back("cartoon"));  // nothing to go back to
  EXPECT_FALSE(s->activate_calibration(999));
  EXPECT_EQ(*s->shells(), (std::vector<std::string>{"cartoon", "human"}));
}

TEST(Store, BlobsAreNamedByTheirHashAndDamageIsFound) {
  testing::TempDir dir;
  auto s = open_store(dir.path());
  const auto hash = s->put_blob("lookup table bytes");
  ASSERT_TRUE(hash);
  EXPECT_EQ(hash->size(), 64u);
  EXPECT_EQ(*hash, content_hash("lookup table bytes"));
  EXPECT_TRUE(s->check_blob(*hash));
  EXPECT_EQ(*s->put_blob("lookup table bytes"), *hash);  // the same content, the same blob
  testing::write_file(s->blob_path(*hash), "lookup table bytez");
  auto damaged = s->check_blob(*hash);
  ASSERT_FALSE(damaged);
  EXPECT_NE(damaged.error().message.find("damaged"), std::string::npos);
  EXPECT_FALSE(s->check_blob(std::string(64, 'a')));
  ASSERT_TRUE(s->put_blob("lookup table bytes"));  // a damaged blob is rewritten
  EXPECT_TRUE(s->check_blob(*hash));
}

TEST(Store, AFileBecomesABlobByAHardLinkThatSharesItsCopy) {
  testing::TempDir dir;
  auto s = open_store(dir / "store");
  const std::filesystem::path table = dir / "calibration" / "lut.bin";
  std::filesystem::create_directories(table.parent_path());
  testing::write_file(table, std::string(300000, 'x') + "end");  // over one read's piece
  const auto hash = s->put_blob_file(table);
  ASSERT_TRUE(hash) << hash.error().message;
  EXPECT_EQ(*hash, content_hash(std::string(300000, 'x') + "end"));
  EXPECT_EQ(*file_content_hash(table), *hash);
  EXPECT_TRUE(s->check_blob(*hash));
  EXPECT_TRUE(std::filesystem::equivalent(table, s->blob_path(*hash)));  // one copy on disk
  EXPECT_EQ(std::filesystem::hard_link_count(table), 2u);
  for (const auto& e : std::filesystem::directory_iterator(dir / "store" / "blobs")) {
    EXPECT_FALSE(e.path().filename().string().starts_with(".")) << "a temporary was left: " << e.path();
  }
  EXPECT_EQ(*s->put_blob_file(table), *hash);  // again: the blob is there already
  EXPECT_FALSE(s->put_blob_file(dir / "none.bin"));
  EXPECT_FALSE(file_content_hash(dir / "none.bin"));
}

TEST(Store, PruningKeepsTheActiveAndTheNewestOthersAndDeletesTheRestWithTheirBlobs) {
  testing::TempDir dir;
  auto s = open_store(dir.path());
  std::vector<int64_t> human;
  std::vector<std::string> blobs;
  for (int i = 0; i < 6; ++i) {
    blobs.push_back(*s->put_blob(fmt::format("table {}", i)));
    human.push_back(*s->add_calibration("human", blobs.back(), fmt::format("cal/{}", i), {}, 100 + i));
    ASSERT_TRUE(s->activate_calibration(human.back()));
  }
  ASSERT_TRUE(s->roll_back("human"));  // 4 active now: 5 is the newest retired
  const int64_t cartoon = *s->add_calibration("cartoon", blobs[0], "cal/c", {}, 50);  // shares table 0
  ASSERT_TRUE(s->activate_calibration(cartoon));
  const std::string stray = *s->put_blob("a blob no calibration names");
  const int64_t run = *s->add_accuracy_run(human[0], 300, {{"median_mm", 1.5}});
  // A power cut's temporary: an old one goes, a new one (being written) stays.
  const auto old_temporary = s->blob_path("x").parent_path() / ".abc.XXXXXX";
  const auto new_temporary = s->blob_path("x").parent_path() / ".def.XXXXXX";
  testing::write_file(old_temporary, "torn");
  testing::write_file(new_temporary, "being written");
  std::filesystem::last_write_time(old_temporary, std::filesystem::file_time_type::clock::now() - std::chrono::hours(1));

  const auto pruned = s->prune_calibrations("human", 2);
  ASSERT_TRUE(pruned) << pruned.error().message;
  std::vector<int64_t> ids;
  for (const auto& r : *pruned) ids.push_back(r.id);
  EXPECT_EQ(ids, (std::vector<int64_t>{human[2], human[1], human[0]}));  // newest first; 5 and 3 kept
  std::vector<int64_t> left;
  const auto kept = *s->calibrations("human");
  for (const auto& r : kept) left.push_back(r.id);
  EXPECT_EQ(left, (std::vector<int64_t>{human[5], human[4], human[3]}));
  EXPECT_EQ((*s->active_calibration("human"))->id, human[4]);
  EXPECT_EQ((*s->active_calibration("cartoon"))->id, cartoon);
  EXPECT_TRUE(s->check_blob(blobs[0]));  // the cartoon's calibration still names it
  EXPECT_FALSE(s->check_blob(blobs[1]));
  EXPECT_FALSE(s->check_blob(blobs[2]));
  for (int i = 3; i < 6; ++i) EXPECT_TRUE(s->check_blob(blobs[static_cast<size_t>(i)])) << i;
  EXPECT_FALSE(s->check_blob(stray));
  EXPECT_FALSE(std::filesystem::exists(old_temporary));
  EXPECT_TRUE(std::filesystem::exists(new_temporary));
  const auto runs = *s->accuracy_runs();
  ASSERT_EQ(runs.size(), 1u);  // the run's results stay, without the calibration
  EXPECT_EQ(runs[0].at("id"), run);
  EXPECT_TRUE(runs[0].at("calibration").is_null());
  EXPECT_EQ(runs[0].at("results").at("median_mm"), 1.5);
  EXPECT_EQ(*s->integrity_check(), "ok");
  // Rolling back still works within what is kept; pruning again deletes nothing more.
  ASSERT_TRUE(s->roll_back("human"));
  EXPECT_TRUE(s->prune_calibrations("human", 2)->empty());
  EXPECT_FALSE(s->prune_calibrations("human", -1));
}

TEST(Store, SessionsEventsSettingsAndAccuracyRuns) {
  testing::TempDir dir;
  auto s = open_store(dir.path());
  const int64_t session = *s->begin_session("human", 1000);
  ASSERT_TRUE(s->add_events(session, {{0, session, 1100, "touch", "cheek_left", "normal", {{"id", 3}}},
                                      {0, session, 1200, "response", "cheek_left", "normal", {{"text", "You're touching my left cheek."}}}}));
  ASSERT_TRUE(s->end_session(session, 2000));
  EXPECT_FALSE(s->end_session(999, 1));
  const auto events = *s->events(session);
  ASSERT_EQ(events.size(), 2u);
  EXPECT_EQ(events[1].detail.at("text"), "You're touching my left cheek.");
  EXPECT_EQ(events[0].region, "cheek_left");
  const auto sessions = *s->sessions();
  ASSERT_EQ(sessions.size(), 1u);
  EXPECT_EQ(sessions[0].ended, 2000);
  ASSERT_TRUE(s->set_setting("sense.min_confidence", 0.9));
  ASSERT_TRUE(s->set_setting("sense.min_confidence", 0.85));
  EXPECT_EQ(**s->setting("sense.min_confidence"), 0.85);
  EXPECT_FALSE(s->setting("nothing")->has_value());
  EXPECT_FALSE(s->set_setting("", 1));
  ASSERT_TRUE(s->add_accuracy_run(std::nullopt, 5, {{"recall", 1.0}}));
  EXPECT_EQ(s->accuracy_runs()->at(0).at("results").at("recall"), 1.0);
  // All of it survives closing and opening again.
  s.reset();
  auto again = open_store(dir.path());
  EXPECT_EQ(again->events(session)->size(), 2u);
  EXPECT_EQ(**again->setting("sense.min_confidence"), 0.85);
}

TEST(Store, DeletingASessionTakesItsEventsAndNothingElse) {
  testing::TempDir dir;
  auto s = open_store(dir.path());
  const int64_t kept = *s->begin_session("human", 1000), gone = *s->begin_session("human", 3000);
  ASSERT_TRUE(s->add_events(kept, {{0, kept, 1100, "touch", "chin", "normal", {}}}));
  ASSERT_TRUE(s->add_events(gone, {{0, gone, 3100, "nihss", "none", "normal", {{"trainee", "A. Student"}}}}));
  ASSERT_TRUE(s->delete_session(gone));
  EXPECT_FALSE(s->delete_session(gone));  // no such session: nothing changes
  ASSERT_EQ(s->sessions()->size(), 1u);
  EXPECT_EQ(s->sessions()->at(0).id, kept);
  EXPECT_TRUE(s->events(gone)->empty());
  EXPECT_EQ(s->events(kept)->size(), 1u);
}

TEST(StorePowerLoss, KilledAtFiftyRandomPointsTheStoreOpensWholeWithOneActiveCalibrationPerShell) {
  testing::TempDir dir;
  {
    // Both shells start with an active calibration.
    auto s = open_store(dir.path());
    for (const char* shell : {"human", "cartoon"}) {
      const int64_t id = *s->add_calibration(shell, *s->put_blob(std::string("first ") + shell), "cal/0", {}, 1);
      ASSERT_TRUE(s->activate_calibration(id));
    }
  }
  std::mt19937 rng(2026);
  std::uniform_int_distribution<int> after_ms(20, 400);
  int64_t calibrations_before = 0;
  testing::TempDir logs;
  for (int k = 0; k < 50; ++k) {
    // The random delay counts from the writer's "writing", so that a slow start on a loaded
    // machine does not move a kill before its first write.
    testing::BackgroundProgram writer({TOUCHSHELL_TOOL_PATH, "store", "stress", "--dir", dir.path().string(), "--seed", std::to_string(k + 1)},
                                      logs / "stress.log");
    ASSERT_TRUE(writer.wait_for_log("store stress: writing", std::chrono::minutes(1))) << writer.log();
    std::this_thread::sleep_for(std::chrono::milliseconds(after_ms(rng)));
    ASSERT_TRUE(writer.signal(SIGKILL));
    ASSERT_EQ(writer.wait_exit(std::chrono::seconds(10)), 128 + SIGKILL) << "the writer ended by itself, before it was killed: " << writer.log();
    auto s = Store::open(dir.path());
    ASSERT_TRUE(s) << "kill " << k << ": " << s.error().message;
    ASSERT_EQ(*(*s)->integrity_check(), "ok") << "kill " << k;
    for (const char* shell : {"human", "cartoon"}) {
      const auto all = *(*s)->calibrations(shell);
      int active = 0;
      for (const auto& c : all) active += c.status == CalibrationStatus::active;
      ASSERT_EQ(active, 1) << "kill " << k << ", shell " << shell;
      const auto current = *(*s)->active_calibration(shell);
      ASSERT_TRUE(current.has_value());
      EXPECT_TRUE((*s)->check_blob(current->lut_hash)) << "kill " << k << ": the active table is not whole";
    }
    const auto sessions = (*s)->sessions();
    ASSERT_TRUE(sessions) << "kill " << k;
    for (const auto& session : *sessions) ASSERT_TRUE((*s)->events(session.id)) << "kill " << k;
    const auto human = (*s)->calibrations("human")->size() + (*s)->calibrations("cartoon")->size();
    EXPECT_GE(static_cast<int64_t>(human), calibrations_before);  // nothing committed is lost
    calibrations_before = static_cast<int64_t>(human);
  }
  // The writer got work done between kills. Each round writes for 20 to 400 ms; it commits
  // a calibration every 100 to 300 ms on a loaded machine (the suite runs two tests at once,
  // one of them a browser), so 50 rounds make 30 or more. At least one round in five.
  EXPECT_GT(calibrations_before, 10);
}

}  // namespace
}  // namespace touchshell::store
