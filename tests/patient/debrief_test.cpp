// The debrief: the trainee's NIHSS scored item by item against the findings in force when it
// was entered, the checklist from the log, and its JSON. Sessions in the export's JSON
// (tests/patient/sessions: one recorded from the daemon, three written in its shape to
// reach the other rules) are scored against totals worked out by hand.
#include "touchshell/patient/debrief.h"

#include <gtest/gtest.h>

#include "test_support.h"

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace touchshell::patient {
namespace {

std::vector<SessionEntry> recorded(const std::string& name) {
  std::ifstream in(testing::source_dir() / "tests/patient/sessions" / (name + ".json"));
  EXPECT_TRUE(in) << name;
  const nlohmann::json j = nlohmann::json::parse(in);
  std::vector<SessionEntry> log;
  for (const auto& e : j) log.push_back({e["t_s"].get<double>(), e["kind"], e["region"], e["detail"]});
  return log;
}

const ChecklistItem& item(const Debrief& d, const std::string& id) {
  for (const ChecklistItem& c : d.checklist) {
    if (c.id == id) return c;
  }
  ADD_FAILURE() << "no checklist item " << id;
  static const ChecklistItem none;
  return none;
}

TEST(Nihss, TheFindingsScoreAndEntriesAreChecked) {
  Findings f;
  f.mode = Mode::neurological;
  f.facial_palsy = 2;
  f.language = 1;
  const NihssScores s = nihss_of(f);
  EXPECT_EQ(s.at("4"), 2);
  EXPECT_EQ(s.at("9"), 1);
  EXPECT_EQ(s.size(), nihss_items().size());
  f.mode = Mode::normal;
  EXPECT_EQ(nihss_of(f).at("4"), 0);  // normal mode: nothing acts
  EXPECT_FALSE(nihss_from_json(nlohmann::json::parse(R"({"5a": 1})")));
  const auto wrong = nihss_from_json(nlohmann::json::parse(R"({"4": 4})"));
  ASSERT_FALSE(wrong);
  EXPECT_EQ(wrong.error().message, "nihss: 4 (Facial palsy) must be a whole number from 0 to 3");
  EXPECT_FALSE(nihss_from_json(nlohmann::json::parse(R"({"4": 1.5})")));
}

// Hand-computed: at 8:00 on the case's clock the worsening case is at its second step, right
// side: 1b 1 + 4 2 + 8 1 + 9 1 + 10 1 = 6. The trainee entered 1b 1, 4 2, 9 1, 10 1 and
// missed the sensory loss (8 entered 0): 5, item 8 missed.
TEST(Debrief, WorseningSessionScoresAgainstTheFindingsWhenEntered) {
  const Debrief d = debrief(recorded("worsening"));
  EXPECT_EQ(d.case_id, "worsening");
  EXPECT_EQ(d.trainee, "J. Nurse");
  ASSERT_TRUE(d.score);
  EXPECT_EQ(d.score->expected_total, 6);
  EXPECT_EQ(d.score->entered_total, 5);
  EXPECT_EQ(d.score->missed, std::vector<std::string>{"8"});
  EXPECT_NEAR(d.score->at_s, 480, 1e-3);
  EXPECT_TRUE(item(d, "sensation_both_sides").done);
  EXPECT_NEAR(*item(d, "sensation_both_sides").at_s, 390, 1e-3);  // the right side first at 6:30
  EXPECT_TRUE(item(d, "double_stimulation").done);                // stimulus 3: both cheeks
  EXPECT_NEAR(*item(d, "double_stimulation").at_s, 410.1, 1e-3);
  EXPECT_TRUE(item(d, "show_teeth").done);
  EXPECT_FALSE(item(d, "raise_eyebrows").done);
  EXPECT_TRUE(item(d, "questions").done);
  EXPECT_FALSE(item(d, "visual_fields").done);
  ASSERT_TRUE(d.first_correct_s);
  EXPECT_NEAR(*d.first_correct_s, 480, 1e-3);
  // The timeline: the patient's view of touches, not the sensor's.
  for (const SessionEntry& e : d.timeline) EXPECT_NE(e.kind, "touch");
}

// Hand-computed: Bell's palsy, left, peripheral, complete: 4 = 3, total 3. Entered after the
// case ended and after the instructor reset the patient to normal: scored against the
// findings at the case's end. Only item 4 entered (3, right): 3; the nine left blank are missed.
TEST(Debrief, BellsPalsyEnteredAfterTheEndScoresAgainstTheEnd) {
  const Debrief d = debrief(recorded("bells_palsy"));
  ASSERT_TRUE(d.score);
  EXPECT_EQ(d.score->expected_total, 3);
  EXPECT_EQ(d.score->entered_total, 3);
  EXPECT_EQ(d.score->missed.size(), 9u);
  EXPECT_EQ(std::count(d.score->missed.begin(), d.score->missed.end(), "4"), 0);
  EXPECT_TRUE(item(d, "raise_eyebrows").done);
  EXPECT_TRUE(item(d, "visual_fields").done);
  EXPECT_FALSE(item(d, "sensation_both_sides").done);
  EXPECT_NEAR(*d.first_correct_s, 200, 1e-3);
}

// Hand-computed: hypoglycaemia before glucose, left: 1a 1 + 1b 1 + 4 2 + 9 1 + 10 1 = 6, all
// entered right at 1:00; after glucose (normal) the second entry of zeros scores 0 of 0. The
// debrief shows the last entry; the first correct finding stays at 1:00.
TEST(Debrief, HypoglycaemiaScoresEachEntryAtItsTime) {
  const std::vector<SessionEntry> log = recorded("hypoglycaemia");
  const Debrief d = debrief(log);
  ASSERT_TRUE(d.score);
  EXPECT_EQ(d.score->expected_total, 0);
  EXPECT_EQ(d.score->entered_total, 0);
  EXPECT_TRUE(d.score->missed.empty());
  ASSERT_TRUE(d.first_correct_s);
  EXPECT_NEAR(*d.first_correct_s, 60, 1e-3);
  // The first entry alone: 6 of 6.
  const Debrief early = debrief(std::vector<SessionEntry>(log.begin(), log.begin() + 3));
  ASSERT_TRUE(early.score);
  EXPECT_EQ(early.score->expected_total, 6);
  EXPECT_EQ(early.score->entered_total, 6);
  EXPECT_TRUE(early.score->missed.empty());
}

// Recorded from touchshelld on the sim board (its store's events, as the JSON export has
// them): the worsening case at 30 times, ended by the panel at its second step (5:00 to
// 10:00 on its clock), then a trainee's entry. Hand-computed against the second step, right
// side: 1b 1 + 4 2 + 8 1 + 9 1 + 10 1 = 6. Entered 1a 1, 1b 2, 1c 1, 2 1, 4 3, 9 2, 10 1 (the
// third step's grades, which never came): 11; wrong: 1a, 1b, 1c, 2, 4, 8 and 9.
TEST(Debrief, ARecordedSessionScoresAgainstTheStepInForceAtTheEnd) {
  const Debrief d = debrief(recorded("recorded_worsening"));
  EXPECT_EQ(d.case_id, "worsening");
  ASSERT_TRUE(d.score);
  EXPECT_EQ(d.score->expected_total, 6);
  EXPECT_EQ(d.score->entered_total, 11);
  EXPECT_EQ(d.score->missed, (std::vector<std::string>{"1a", "1b", "1c", "2", "4", "8", "9"}));
  EXPECT_NEAR(d.score->at_s, 18.19, 0.01);  // real seconds from the start
  EXPECT_FALSE(item(d, "sensation_both_sides").done);
  bool said = false;
  for (const SessionEntry& e : d.timeline) said = said || (e.kind == "say" && e.detail.value("text", "") == "I feel dizzy, nurse.");
  EXPECT_TRUE(said);
}

TEST(Debrief, TheJsonCarriesTheScoreAndTheTimelineInWords) {
  const Debrief d = debrief(recorded("worsening"));
  const nlohmann::json j = to_json(d);
  EXPECT_EQ(j["score"]["missed"], nlohmann::json::array({"8"}));
  EXPECT_EQ(j["score"]["expected_total"], 6);
  ASSERT_FALSE(j["timeline"].empty());
  bool dull = false;
  for (const auto& e : j["timeline"]) dull = dull || e["text"] == "touched cheek_right (right): dull";
  EXPECT_TRUE(dull) << j["timeline"].dump();
}

// Two cases in one session: an entry for the first, made after the second started, is the
// first's and is scored against the first's end; the second, unscored, has none.
TEST(Debrief, EachCaseRunOfASessionHasItsOwnDebrief) {
  Findings a, b;
  a.mode = b.mode = Mode::neurological;
  a.facial_palsy = 2;
  b.facial_palsy = 3;
  b.palsy = Palsy::peripheral;
  const std::vector<SessionEntry> log = {
      {0, "case", "none", {{"event", "started"}, {"id", "worsening"}, {"title", "A"}}},
      {0, "mode_change", "none", {{"findings", to_json(a)}}},
      {20, "touched", "cheek_left", {{"side", "left"}, {"stimulus", 1}}},
      {60, "case", "none", {{"event", "ended"}}},
      {100, "case", "none", {{"event", "started"}, {"id", "bells_palsy"}, {"title", "B"}}},
      {100, "mode_change", "none", {{"findings", to_json(b)}}},
      {130, "nihss", "none", {{"trainee", "first"}, {"run", 0}, {"items", {{"4", 2}}}}},
      {140, "touched", "cheek_right", {{"side", "right"}, {"stimulus", 2}}}};
  const auto runs = case_runs(log);
  ASSERT_EQ(runs.size(), 2u);
  EXPECT_EQ(runs[1].case_id, "bells_palsy");
  const Debrief first = debrief(log, 0);
  EXPECT_EQ(first.case_id, "worsening");
  ASSERT_TRUE(first.score);
  EXPECT_EQ(first.score->expected_total, 2);  // the first case's palsy, not the second's
  EXPECT_EQ(first.score->entered_total, 2);
  EXPECT_EQ(first.trainee, "first");
  EXPECT_FALSE(item(first, "sensation_both_sides").done);  // the right side was touched in the second case
  const Debrief last = debrief(log);
  EXPECT_EQ(last.run, std::optional<size_t>(1));
  EXPECT_EQ(last.case_id, "bells_palsy");
  EXPECT_FALSE(last.score) << "the entry was the first case's";
  for (const SessionEntry& e : last.timeline) EXPECT_NE(e.kind, "nihss");
}

TEST(Debrief, ASessionWithoutACaseOrAnEntry) {
  const Debrief d = debrief({{10, "touched", "chin", {{"side", "midline"}, {"stimulus", 1}}}});
  EXPECT_TRUE(d.case_id.empty());
  EXPECT_FALSE(d.score);
  EXPECT_FALSE(item(d, "sensation_both_sides").done);
}

}  // namespace
}  // namespace touchshell::patient
