// Cases: the file's checks (each error names the field's path), the fields in lines, and the
// timeline: timed steps, steps after the one before, triggers, "next", pause and speed.
#include "touchshell/patient/case.h"

#include <gtest/gtest.h>

#include "test_support.h"

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace touchshell::patient {
namespace {

constexpr Nanoseconds kS = 1'000'000'000;

std::string minimal(const std::string& steps, const std::string& extra = "") {
  return R"({"title": "T", "patient": {"name": "Ann Lee", "age": 70}, "last_known_well_min": 60, )" + extra + R"("steps": )" + steps + "}";
}

Case parsed(const std::string& text) {
  auto c = case_from_json(text, "t", "t.json");
  EXPECT_TRUE(c) << c.error().message;
  return c ? *c : Case{};
}

std::string error_of(const std::string& text) {
  auto c = case_from_json(text, "t", "t.json");
  EXPECT_FALSE(c) << "accepted: " << text;
  return c ? "" : c.error().message;
}

TEST(Case, ABadFieldIsNamedWithItsPath) {
  EXPECT_EQ(error_of("{"), "t.json: not valid JSON");
  EXPECT_EQ(error_of(R"({"patient": {"name": "A", "age": 1}, "last_known_well_min": 1, "steps": []})"), "t.json: title: missing (a string)");
  EXPECT_EQ(error_of(minimal("[]", R"("colour": 1, )")).rfind("t.json: colour: unknown key", 0), 0u);
  EXPECT_EQ(error_of(minimal(R"([{"label": "a", "at_s": 0, "findings": {"facial_palsy": 5}}])")),
            "t.json: steps[0].findings.facial_palsy: facial_palsy is 5; it goes from 0 to 3");
  EXPECT_EQ(error_of(minimal(R"([{"label": "a", "on_touch": "elbow", "note": "n"}])")), "t.json: steps[0].on_touch: \"elbow\" is not a region");
  EXPECT_NE(error_of(minimal(R"([{"label": "a", "on_command": "dance", "note": "n"}])")).find("steps[0].on_command: \"dance\" is not an exam command"), std::string::npos);
  EXPECT_EQ(error_of(minimal(R"([{"label": "a", "at_s": 0, "on_next": "Go", "note": "n"}])")),
            "t.json: steps[0]: needs exactly one of at_s, after_s, on_touch, on_command and on_next");
  EXPECT_EQ(error_of(minimal(R"([{"label": "a", "at_s": 60, "note": "n"}, {"label": "b", "at_s": 30, "note": "n"}])")),
            "t.json: steps[1].at_s: is 30 s, before the step before it (60 s): steps come in order");
  EXPECT_NE(error_of(minimal(R"([{"label": "a", "at_s": 0, "say": "sing"}])")).find("steps[0].say: \"sing\" is not one of the case's lines"), std::string::npos);
  EXPECT_EQ(error_of(minimal(R"([{"label": "a", "at_s": 0}])")), "t.json: steps[0]: does nothing: give it findings, say, say_text or a note");
  EXPECT_EQ(error_of(minimal("[]", R"("lines": {"touched": {"elbow": "x"}}, )")), "t.json: lines: touched.elbow: not a region");
  EXPECT_EQ(error_of(R"({"title": "T", "patient": {"name": "A", "age": 70.5}, "last_known_well_min": 1, "steps": []})"),
            "t.json: patient.age: must be a whole number of years");
}

TEST(Case, StepsFindingsAccumulateOverTheOnesBefore) {
  const Case c = parsed(minimal(R"([{"label": "a", "at_s": 0, "findings": {"facial_palsy": 2}},
                                     {"label": "b", "at_s": 10, "findings": {"language": 1}}])",
                                R"("findings": {"mode": "neurological", "affected": "right"}, )"));
  ASSERT_EQ(c.steps.size(), 2u);
  EXPECT_EQ(c.start.affected, Side::right);
  EXPECT_EQ(c.steps[1].findings->facial_palsy, 2);  // kept from the step before
  EXPECT_EQ(c.steps[1].findings->language, 1);
  EXPECT_EQ(c.steps[1].findings->affected, Side::right);
}

TEST(Case, LinesFillInTheCasesFields) {
  const Case c = parsed(minimal("[]", R"("lines": {"named": {"name": "I'm {name}, {first_name} to you.", "month": "It's {month}, I'm {age}. {weather}"}}, )"));
  const PatientLines l = filled_lines(c, 12);
  EXPECT_EQ(l.named.at("name"), "I'm Ann Lee, Ann to you.");
  EXPECT_EQ(l.named.at("month"), "It's December, I'm 70. {weather}");
  EXPECT_EQ(l.named.at("greeting"), default_lines().named.at("greeting"));  // not the case's: the default
}

TEST(CaseRun, TimedStepsComeInOrderOnTheClockWithPauseAndSpeed) {
  const Case c = parsed(minimal(R"([{"label": "a", "at_s": 0, "note": "n0"}, {"label": "b", "at_s": 60, "findings": {"mode": "neurological", "facial_palsy": 1}},
                                     {"label": "c", "after_s": 30, "note": "n2"}])"));
  CaseRun run(c, 100 * kS, 5, 2.0);  // twice real time
  auto a = run.tick(100 * kS);
  ASSERT_EQ(a.size(), 1u);
  EXPECT_EQ(a[0].note, "n0");
  EXPECT_TRUE(run.tick(129 * kS).empty());  // 58 s on the case's clock
  run.pause(129 * kS);
  EXPECT_TRUE(run.tick(200 * kS).empty());  // paused: the clock stands at 58 s
  EXPECT_DOUBLE_EQ(run.clock_s(200 * kS), 58.0);
  run.resume(200 * kS);
  a = run.tick(201 * kS);  // 60 s
  ASSERT_EQ(a.size(), 1u);
  ASSERT_TRUE(a[0].findings);
  EXPECT_EQ(a[0].findings->facial_palsy, 1);
  EXPECT_TRUE(run.tick(215 * kS).empty());  // 88 s: the last is 30 s after the one before (90 s)
  a = run.tick(216 * kS);
  ASSERT_EQ(a.size(), 1u);
  EXPECT_TRUE(run.finished());
  EXPECT_DOUBLE_EQ(run.since_last_known_well_s(216 * kS), 3600 + 90.0);
  const nlohmann::json s = run.state(216 * kS);
  EXPECT_DOUBLE_EQ(s["window_left_s"].get<double>(), kThrombolysisWindowS - 3690);
  EXPECT_DOUBLE_EQ(s["steps"][1]["came_at_s"].get<double>(), 60.0);
}

TEST(CaseRun, TriggersWaitForTheStepBeforeAndNextBringsTheWaitingStep) {
  const Case c = parsed(minimal(R"([{"label": "a", "on_touch": "cheek_left", "note": "touched"},
                                     {"label": "b", "on_command": "show_teeth", "note": "teeth"},
                                     {"label": "c", "at_s": 600, "note": "late"},
                                     {"label": "d", "after_s": 5, "note": "after"},
                                     {"label": "e", "on_next": "Give glucose", "say_text": "Thanks, {first_name} feels better."}])"));
  CaseRun run(c, 0, 1);
  EXPECT_TRUE(run.command_given("show_teeth", kS).empty());  // b waits for a
  EXPECT_TRUE(run.touched(Region::cheek_right, kS).empty());
  EXPECT_EQ(run.touched(Region::cheek_left, 2 * kS).size(), 1u);
  EXPECT_EQ(run.command_given("show_teeth", 3 * kS).size(), 1u);
  auto a = run.next(4 * kS);  // the clock jumps to 600 s: c comes, d 5 s later
  ASSERT_EQ(a.size(), 1u);
  EXPECT_EQ(a[0].note, "late");
  EXPECT_DOUBLE_EQ(run.clock_s(4 * kS), 600.0);
  EXPECT_TRUE(run.tick(8 * kS).empty());
  a = run.tick(9 * kS);
  ASSERT_EQ(a.size(), 1u);
  EXPECT_EQ(a[0].note, "after");
  a = run.next(10 * kS);
  ASSERT_EQ(a.size(), 1u);
  EXPECT_EQ(a[0].say_text, "Thanks, Ann feels better.");
  EXPECT_TRUE(run.finished());
  EXPECT_TRUE(run.next(11 * kS).empty());
}

TEST(ShippedCases, EachPassesTheChecks) {
  int n = 0;
  for (const auto& entry : std::filesystem::directory_iterator(testing::source_dir() / "cases")) {
    if (entry.path().extension() != ".json") continue;
    std::ifstream in(entry.path());
    std::stringstream text;
    text << in.rdbuf();
    auto c = case_from_json(text.str(), entry.path().stem().string(), entry.path().string());
    ASSERT_TRUE(c) << c.error().message;
    EXPECT_FALSE(c->steps.empty()) << entry.path();
    EXPECT_FALSE(c->goals.empty()) << entry.path();
    ++n;
  }
  EXPECT_EQ(n, 6);  // left and right MCA, brainstem, Bell's palsy, hypoglycaemia, worsening
}

TEST(ShippedCases, TheWorseningCaseGoesFromOneToThreeInTenMinutes) {
  std::ifstream in(testing::source_dir() / "cases" / "worsening.json");
  std::stringstream text;
  text << in.rdbuf();
  auto c = case_from_json(text.str(), "worsening", "worsening.json");
  ASSERT_TRUE(c) << c.error().message;
  CaseRun run(*c, 0, 1);
  EXPECT_EQ(run.findings().facial_palsy, 1);
  run.tick(0);
  run.tick(300 * kS);
  EXPECT_EQ(run.findings().facial_palsy, 2);
  run.tick(599 * kS);
  EXPECT_EQ(run.findings().facial_palsy, 2);
  run.tick(600 * kS);
  EXPECT_EQ(run.findings().facial_palsy, 3);
}

}  // namespace
}  // namespace touchshell::patient
