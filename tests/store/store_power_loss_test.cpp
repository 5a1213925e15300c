// The store under power loss as a disk sees it (crash_vfs.h): a day's commits (calibrations
// switched and rolled back, a session's events, settings, a close with its checkpoint) are
// cut at every write and sync they make, more than a thousand points in all, each with
// what was not synced lost and the last write torn. After each, the store opens with
// SQLite's own VFS whole, with exactly one active calibration per shell and its table, and
// with either everything the cut call wrote or nothing of it; every call that had returned
// is there.
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <algorithm>
#include <functional>
#include <optional>

#include "crash_vfs.h"
#include "test_support.h"
#include "touchshell/store/store.h"

namespace touchshell::store {
namespace {

using nlohmann::json;

// The store as a reboot finds it, in what the test compares.
json observe(Store& s) {
  // Each result kept whole: a loop over *s.shells() would outlive the Result it points into.
  json state;
  const auto shells = s.shells();
  for (const std::string& shell : *shells) {
    const auto calibrations = s.calibrations(shell);
    for (const auto& c : *calibrations) state["calibrations"][shell].push_back({c.id, to_string(c.status), c.lut_hash, c.metrics});
  }
  const auto sessions = s.sessions();
  for (const auto& session : *sessions) {
    state["sessions"].push_back({session.id, session.ended ? json(*session.ended) : json(), s.events(session.id)->size()});
  }
  for (const char* key : {"sense.min_confidence", "web.login_sessions"}) {
    const auto value = *s.setting(key);
    state["settings"][key] = value ? *value : json();
  }
  state["accuracy_runs"] = s.accuracy_runs()->size();
  return state;
}

struct Blobs {
  std::string human_first, human_second, cartoon_first, cartoon_second;
};

// A store with both shells calibrated, a finished session and a setting, closed.
Blobs make_base(const std::filesystem::path& folder) {
  auto s = Store::open(folder);
  if (!s) throw std::runtime_error(s.error().message);
  Store& store = **s;
  Blobs b{*store.put_blob("human table 1"), *store.put_blob("human table 2"), *store.put_blob("cartoon table 1"),
          *store.put_blob("cartoon table 2")};
  if (!store.activate_calibration(*store.add_calibration("human", b.human_first, "cal/1", {{"rms_px", 0.2}}, 1000))) throw std::runtime_error("base");
  if (!store.activate_calibration(*store.add_calibration("cartoon", b.cartoon_first, "cal/2", {}, 1100))) throw std::runtime_error("base");
  const int64_t session = *store.begin_session("human", 1200);
  if (!store.add_events(session, {{0, session, 1300, "touch", "chin", "normal", {}}})) throw std::runtime_error("base");
  if (!store.end_session(session, 1400)) throw std::runtime_error("base");
  if (!store.set_setting("sense.min_confidence", 0.8)) throw std::runtime_error("base");
  return b;
}

// What a day does to the store, one call per step; the ids a step makes are kept for the
// later ones. Each step is a commit, or a close (its checkpoint writes the database file).
struct Day {
  std::filesystem::path folder;
  Blobs blobs;
  std::unique_ptr<Store> store;
  int64_t human = 0, cartoon = 0, session = 0, second_session = 0;

  static std::vector<EventRecord> events(int64_t session, int64_t from, int n) {
    std::vector<EventRecord> out;
    for (int k = 0; k < n; ++k) {
      out.push_back({0, session, from + k, "touch", k % 2 ? "left_cheek" : "lips", "normal",
                     {{"pro2", {100 + k, 200 + k}}, {"area_mm2", 80.5 + k}, {"confidence", 0.9}, {"note", std::string(60, 'x')}}});
    }
    return out;
  }

  static json metrics() {
    json m;
    for (int k = 0; k < 80; ++k) m[fmt::format("camera_{}_residual", k)] = 0.1 + 0.001 * k;
    return m;
  }

  Status open() {
    auto s = Store::open(folder);
    if (!s) return s.error();
    store = std::move(*s);
    return {};
  }

  std::vector<std::function<Status()>> steps() {
    auto id_into = [](int64_t& id, Result<int64_t> r) -> Status {
      if (!r) return r.error();
      id = *r;
      return {};
    };
    return {
        [this]() -> Status { return open(); },
        [this]() -> Status { return store->set_setting("sense.min_confidence", 0.9); },
        [this, id_into]() -> Status { return id_into(human, store->add_calibration("human", blobs.human_second, "cal/3", metrics(), 2000)); },
        [this]() -> Status { return store->activate_calibration(human); },
        [this, id_into]() -> Status { return id_into(session, store->begin_session("human", 3000)); },
        [this]() -> Status { return store->add_events(session, events(session, 3100, 40)); },
        [this]() -> Status { return store->add_events(session, events(session, 3200, 40)); },
        [this]() -> Status { return store->add_events(session, events(session, 3300, 40)); },
        [this]() -> Status { return store->end_session(session, 4000); },
        [this]() -> Status {
          json sessions = json::array();
          for (int k = 0; k < 60; ++k) sessions.push_back({{"digest", std::string(64, 'a' + k % 26)}, {"expires", 1e18 + k}});
          return store->set_setting("web.login_sessions", sessions);
        },
        [this, id_into]() -> Status { return id_into(cartoon, store->add_calibration("cartoon", blobs.cartoon_second, "cal/4", metrics(), 4100)); },
        [this]() -> Status { return store->activate_calibration(cartoon); },
        [this]() -> Status { return store->roll_back("human"); },
        [this]() -> Status { return store->delete_session(1); },
        [this]() -> Status {
          auto run = store->add_accuracy_run(cartoon, 4200, {{"recall", 0.98}});
          if (!run) return run.error();
          return {};
        },
        [this]() -> Status {
          store.reset();  // the close checkpoints the log into the database file
          return open();
        },
        [this]() -> Status { return store->activate_calibration(human); },
        [this, id_into]() -> Status { return id_into(second_session, store->begin_session("human", 5000)); },
        [this]() -> Status { return store->add_events(second_session, events(second_session, 5100, 120)); },
        [this]() -> Status { return store->set_setting("sense.min_confidence", 0.85); },
        [this]() -> Status { return store->roll_back("cartoon"); },
        [this]() -> Status {
          store.reset();
          return {};
        },
    };
  }
};

TEST(StorePowerLoss, CutAtEveryWriteAndSyncOfADayTheStoreOpensWholeWithEveryReturnedCallAndOneActiveCalibration) {
  testing::TempDir dir;
  const auto base = dir / "base";
  std::filesystem::create_directories(base);
  const Blobs blobs = make_base(base);

  // The day without a cut: the store after each step, and the steps the disk had seen by
  // then. SQLite's writes follow from the data alone, so every round repeats them exactly.
  std::vector<json> after{};
  std::vector<uint64_t> steps_by{};
  {
    const auto folder = dir / "whole";
    std::filesystem::copy(base, folder, std::filesystem::copy_options::recursive);
    testing::CrashVfs vfs(folder, "touchshell.db", 0);
    vfs.make_default();
    Day day{folder, blobs, nullptr};
    json last;
    for (auto& step : day.steps()) {
      const Status s = step();
      ASSERT_TRUE(s) << s.error().message;
      if (day.store) last = observe(*day.store);
      after.push_back(last);
      steps_by.push_back(vfs.steps());
    }
    ASSERT_FALSE(vfs.crashed());
  }
  testing::CrashVfs::restore_default();
  {
    auto s = Store::open(base);
    ASSERT_TRUE(s);
    const json before = observe(**s);
    after.insert(after.begin(), before);  // after[k]: after k steps
  }
  const uint64_t total = steps_by.back();
  ASSERT_GT(total, 100u) << "the day should make well over a hundred writes and syncs (170 when written)";

  // Every step is cut at least once; write steps again with other torn sectors, to 1,000 rounds.
  const uint64_t rounds = std::max<uint64_t>(1000, total);
  uint64_t torn_or_lost = 0;
  for (uint64_t round = 0; round < rounds; ++round) {
    const uint64_t cut = round % total + 1;
    const size_t during = static_cast<size_t>(std::lower_bound(steps_by.begin(), steps_by.end(), cut) - steps_by.begin());
    const auto folder = dir / fmt::format("round_{}", round);
    std::filesystem::copy(base, folder, std::filesystem::copy_options::recursive);
    size_t failed = 0;  // the first step whose call failed; the day's length: none did
    {
      testing::CrashVfs vfs(folder, "touchshell.db", static_cast<uint32_t>(round));
      vfs.crash_at(cut);
      vfs.make_default();
      Day day{folder, blobs, nullptr};
      auto steps = day.steps();
      for (failed = 0; failed < steps.size(); ++failed) {
        if (!steps[failed]()) break;
      }
      day.store.reset();
      ASSERT_TRUE(vfs.crashed()) << "round " << round << ": the day made fewer writes than without a cut";
      vfs.persist();
    }
    testing::CrashVfs::restore_default();
    const std::string where = fmt::format("round {}, cut at disk step {} of {}, during day step {}", round, cut, total, during);
    // A close reports nothing, so a cut in its checkpoint shows at the next step.
    ASSERT_TRUE(failed == during || failed == during + 1) << where << ": the first call to fail was step " << failed;

    auto reopened = Store::open(folder);
    ASSERT_TRUE(reopened) << where << ": " << reopened.error().message;
    Store& s = **reopened;
    ASSERT_EQ(*s.integrity_check(), "ok") << where;
    for (const char* shell : {"human", "cartoon"}) {
      int active = 0;
      const auto calibrations = s.calibrations(shell);
      for (const auto& c : *calibrations) active += c.status == CalibrationStatus::active;
      ASSERT_EQ(active, 1) << where << ", shell " << shell;
      const auto current = *s.active_calibration(shell);
      ASSERT_TRUE(current);
      ASSERT_TRUE(s.check_blob(current->lut_hash)) << where << ": the active table is not whole";
    }
    const json found = observe(s);
    // The cut step's call wrote all or nothing; what returned before it is all there.
    const bool cut_call_returned = failed != during;
    if (cut_call_returned) {
      ASSERT_EQ(found, after[during + 1]) << where << ": the call returned, so what it wrote must be there";
    } else {
      ASSERT_TRUE(found == after[during] || found == after[during + 1]) << where << ": found " << found.dump() << "\nbefore the step "
                                                                        << after[during].dump() << "\nafter it " << after[during + 1].dump();
      torn_or_lost += found == after[during];
    }
    std::filesystem::remove_all(folder);
  }
  // Most cuts come before a commit's sync, and that commit is lost: the test did cut them.
  EXPECT_GT(torn_or_lost, rounds / 4) << "rounds where the cut call's commit was lost";
  RecordProperty("rounds", static_cast<int>(rounds));
  RecordProperty("disk_steps", static_cast<int>(total));
  fmt::print("{} rounds over {} disk steps; the cut call's commit was lost in {}\n", rounds, total, torn_or_lost);
}

}  // namespace
}  // namespace touchshell::store
