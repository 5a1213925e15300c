// The mode and the NIHSS findings: ranges, JSON, the face at rest, each side's strength.
#include "touchshell/patient/findings.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

namespace touchshell::patient {
namespace {

TEST(Findings, RangesAreTheScalesAndErrorsNameTheItem) {
  Findings f;
  f.facial_palsy = 4;
  auto s = validate_findings(f);
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find("facial_palsy"), std::string::npos);
  f.facial_palsy = 3;
  f.best_gaze = -1;
  EXPECT_FALSE(validate_findings(f));
  f.best_gaze = 2;
  EXPECT_TRUE(validate_findings(f));
  f.extinction = 3;
  s = validate_findings(f);
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find("extinction"), std::string::npos);
}

TEST(Findings, FromJsonKeepsWhatIsLeftOutAndNamesWhatIsWrong) {
  auto f = findings_from_json(nlohmann::json::parse(R"({"mode": "neurological", "affected": "right", "facial_palsy": 2})"));
  ASSERT_TRUE(f) << f.error().message;
  EXPECT_EQ(f->mode, Mode::neurological);
  EXPECT_EQ(f->affected, Side::right);
  EXPECT_EQ(f->facial_palsy, 2);
  auto g = findings_from_json(nlohmann::json::parse(R"({"sensory": 1, "extinction": 1})"), *f);
  ASSERT_TRUE(g);
  EXPECT_EQ(g->facial_palsy, 2);
  EXPECT_EQ(g->sensory, 1);
  EXPECT_EQ(g->extinction, 1);
  for (const char* bad : {R"({"facial_palsy": "two"})", R"({"sensory": 3})", R"({"mode": "asleep"})", R"({"colour": 1})", R"({"ptosis": 1})", R"([1])"}) {
    auto r = findings_from_json(nlohmann::json::parse(bad));
    EXPECT_FALSE(r) << bad;
  }
  auto named = findings_from_json(nlohmann::json::parse(R"({"sensory": 3})"));
  ASSERT_FALSE(named);
  EXPECT_NE(named.error().message.find("sensory"), std::string::npos);
  // The key at fault, for the API's "field": each kind of mistake, and the whole request.
  for (const auto& [bad, key] : std::vector<std::pair<std::string, std::string>>{{R"({"mode": "normal", "facial_palsy": "two"})", "facial_palsy"},
                                                                               {R"({"sensory": 3})", "sensory"},
                                                                               {R"({"best_gaze": -1})", "best_gaze"},
                                                                               {R"({"affected": "both"})", "affected"},
                                                                               {R"({"colour": 1})", "colour"},
                                                                               {R"({"ptosis": 1})", "ptosis"},
                                                                               {R"([1])", ""}}) {
    std::string at_fault = "unset";
    EXPECT_FALSE(findings_from_json(nlohmann::json::parse(bad), {}, &at_fault)) << bad;
    EXPECT_EQ(at_fault, key) << bad;
  }
  Findings out_of_range;
  out_of_range.dysarthria = 7;
  std::string at_fault = "unset";
  EXPECT_FALSE(findings_from_json(nlohmann::json::parse(R"({"sensory": 1})"), out_of_range, &at_fault));
  EXPECT_EQ(at_fault, "") << "a base out of range is the request as a whole";
  EXPECT_EQ(findings_from_json(to_json(*g)).value(), *g);
}

TEST(RestingWeights, FollowTheFindingsOnTheAffectedSide) {
  Findings f;
  f.mode = Mode::neurological;
  f.affected = Side::left;
  f.facial_palsy = 2;
  f.best_gaze = 1;
  f.ptosis = true;
  const auto w = resting_weights(f);
  EXPECT_FLOAT_EQ(w.at("droop_L"), 0.7f);
  EXPECT_EQ(w.count("droop_R"), 0u);
  EXPECT_EQ(w.count("brow_lower_L"), 0u);  // a central palsy spares the forehead
  EXPECT_FLOAT_EQ(w.at("gaze_right"), 0.5f);  // toward the lesion, away from the weak side
  EXPECT_GT(w.at("eyelid_upper_L"), 0.2f);
  f.facial_palsy = 3;
  EXPECT_GT(resting_weights(f).at("brow_lower_L"), 0.2f);
  f.mode = Mode::normal;
  EXPECT_TRUE(resting_weights(f).empty());
}

TEST(Strength, TheAffectedSidesLowerFaceWeakensAndTheForeheadIsSparedUntilComplete) {
  Findings f;
  f.mode = Mode::neurological;
  f.affected = Side::right;
  f.facial_palsy = 2;
  EXPECT_LT(strength(f, Side::right).lower, 0.5);
  EXPECT_DOUBLE_EQ(strength(f, Side::right).upper, 1.0);
  EXPECT_DOUBLE_EQ(strength(f, Side::left).lower, 1.0);
  f.facial_palsy = 3;
  EXPECT_DOUBLE_EQ(strength(f, Side::right).lower, 0.0);
  EXPECT_LT(strength(f, Side::right).upper, 0.5);
}

TEST(MouthByStrength, TheWeakSidesShapesShrinkTheJawAndTheOtherSideStay) {
  const render::MorphWeights viseme = {{"jaw_open", 0.6f}, {"lips_wide_L", 0.5f}, {"lips_wide_R", 0.5f}};
  Findings f;
  f.mode = Mode::neurological;
  f.affected = Side::left;
  f.facial_palsy = 2;
  const auto w = mouth_by_strength(viseme, f);
  EXPECT_FLOAT_EQ(w.at("jaw_open"), 0.6f);  // the jaw is not the facial nerve's
  EXPECT_FLOAT_EQ(w.at("lips_wide_R"), 0.5f);
  EXPECT_NEAR(w.at("lips_wide_L"), 0.5 * strength(f, Side::left).lower, 1e-6);
  f.mode = Mode::normal;
  EXPECT_EQ(mouth_by_strength(viseme, f), viseme);
}

}  // namespace
}  // namespace touchshell::patient
