// The mode and the NIHSS findings: ranges, JSON, the face at rest, each side's strength, and
// whether they fit one lesion.
#include "touchshell/patient/findings.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "patient_testing.h"

namespace touchshell::patient {
namespace {

using face::left_palsy;
float at(const render::MorphWeights& w, const std::string& name) { return face::weight(w, name); }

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

TEST(Consistency, NamesTheLesionAndWarnsWhatDoesNotFitIt) {
  Findings f = left_palsy(2);
  f.sensory = 1;
  f.extinction = 1;
  f.best_gaze = 1;
  auto c = check_consistency(f);
  EXPECT_EQ(c.lesion, "right hemisphere");
  EXPECT_TRUE(c.warnings.empty()) << c.warnings.front();  // a left face, fluent, neglect: a right-hemisphere stroke
  f.gaze_to = Side::left;  // toward the weak side
  c = check_consistency(f);
  ASSERT_EQ(c.warnings.size(), 1u);
  EXPECT_NE(c.warnings[0].find("toward the weak"), std::string::npos);
  f.gaze_to.reset();
  f.language = 2;  // aphasia with a left face
  EXPECT_EQ(check_consistency(f).warnings.size(), 1u);
  // A right face with neglect and no aphasia: warned; with aphasia: fits the left hemisphere.
  Findings r;
  r.mode = Mode::neurological;
  r.affected = Side::right;
  r.facial_palsy = 2;
  r.extinction = 1;
  c = check_consistency(r);
  EXPECT_EQ(c.lesion, "left hemisphere");
  ASSERT_EQ(c.warnings.size(), 1u);
  EXPECT_NE(c.warnings[0].find("neglect"), std::string::npos);
  r.language = 1;
  EXPECT_TRUE(check_consistency(r).warnings.empty());
  // Bell's palsy alone is the facial nerve; with a stroke's signs it is warned.
  Findings bells = left_palsy(3, Palsy::peripheral);
  c = check_consistency(bells);
  EXPECT_EQ(c.lesion, "the left facial nerve (peripheral)");
  EXPECT_TRUE(c.warnings.empty());
  bells.sensory = 1;
  EXPECT_EQ(check_consistency(bells).warnings.size(), 1u);
  // The scale's own rules.
  Findings coma;
  coma.mode = Mode::neurological;
  coma.consciousness = 3;
  EXPECT_EQ(check_consistency(coma).warnings.size(), 1u);
  coma.questions = coma.commands = 2;
  EXPECT_TRUE(check_consistency(coma).warnings.empty());
  // A blown pupil is no hemispheric stroke's sign.
  Findings blown = left_palsy(0);
  blown.pupil_right = {PupilSize::dilated, PupilReaction::fixed};
  ASSERT_EQ(check_consistency(blown).warnings.size(), 1u);
  EXPECT_NE(check_consistency(blown).warnings[0].find("third nerve"), std::string::npos);
  // Normal mode: nothing.
  f.mode = Mode::normal;
  c = check_consistency(f);
  EXPECT_EQ(c.lesion, "");
  EXPECT_TRUE(c.warnings.empty());
}

TEST(Findings, TheExamsItemsRoundTripAndNameTheirKeys) {
  auto f = findings_from_json(nlohmann::json::parse(
      R"({"mode": "neurological", "consciousness": 1, "questions": 2, "commands": 1, "visual_fields": 2, "language": 3,
          "palsy": "peripheral", "gaze_to": "left", "tongue_deviation": true})"));
  ASSERT_TRUE(f) << f.error().message;
  EXPECT_EQ(f->consciousness, 1);
  EXPECT_EQ(f->language, 3);
  EXPECT_EQ(f->palsy, Palsy::peripheral);
  EXPECT_EQ(f->gaze_to, Side::left);
  EXPECT_TRUE(f->tongue_deviation);
  EXPECT_EQ(findings_from_json(to_json(*f)).value(), *f);
  auto pupils = findings_from_json(nlohmann::json::parse(R"({"pupil_left": {"size": "dilated", "reaction": "fixed"}, "pupil_right": {"reaction": "sluggish"}})"), *f);
  ASSERT_TRUE(pupils) << pupils.error().message;
  EXPECT_EQ(pupils->pupil_left, (Pupil{PupilSize::dilated, PupilReaction::fixed}));
  EXPECT_EQ(pupils->pupil_right, (Pupil{PupilSize::normal, PupilReaction::sluggish}));
  EXPECT_EQ(findings_from_json(to_json(*pupils)).value(), *pupils);
  EXPECT_FLOAT_EQ(at(resting_weights(*pupils), "pupil_dilate_L"), 1.0f);
  auto lesion = findings_from_json(nlohmann::json::parse(R"({"gaze_to": "lesion"})"), *f);
  ASSERT_TRUE(lesion);
  EXPECT_FALSE(lesion->gaze_to);
  for (const auto& [bad, key] : std::vector<std::pair<std::string, std::string>>{{R"({"consciousness": 4})", "consciousness"},
                                                                               {R"({"language": -1})", "language"},
                                                                               {R"({"palsy": "bells"})", "palsy"},
                                                                               {R"({"gaze_to": "up"})", "gaze_to"},
                                                                               {R"({"tongue_deviation": "yes"})", "tongue_deviation"},
                                                                               {R"({"pupil_left": {"size": "huge"}})", "pupil_left"},
                                                                               {R"({"pupil_right": {"colour": "blue"}})", "pupil_right"},
                                                                               {R"({"pupil_right": "fixed"})", "pupil_right"}}) {
    std::string at_fault;
    const auto r = findings_from_json(nlohmann::json::parse(bad), {}, &at_fault);
    ASSERT_FALSE(r) << bad;
    EXPECT_EQ(at_fault, key) << bad;
    EXPECT_NE(r.error().message.find(key), std::string::npos) << r.error().message;
  }
}

TEST(RestingWeights, TheLidsFallWithConsciousnessAndBellsPalsyTakesTheForehead) {
  Findings f;
  f.mode = Mode::neurological;
  EXPECT_EQ(at(resting_weights(f), "eyelid_upper_L"), 0.0f);
  f.consciousness = 1;
  EXPECT_GT(at(resting_weights(f), "eyelid_upper_L"), 0.3f);
  EXPECT_LT(at(resting_weights(f), "eyelid_upper_L"), 0.6f);
  f.consciousness = 2;
  EXPECT_GT(at(resting_weights(f), "eyelid_upper_R"), 0.8f);
  const Findings bells = left_palsy(2, Palsy::peripheral);
  EXPECT_GT(at(resting_weights(bells), "brow_lower_L"), 0.2f);
  EXPECT_GT(at(resting_weights(bells), "eye_wide_L"), 0.2f);
  EXPECT_EQ(at(resting_weights(left_palsy(2)), "brow_lower_L"), 0.0f);
  EXPECT_DOUBLE_EQ(strength(bells, Side::left).upper, strength(bells, Side::left).lower);
  Findings gaze = left_palsy(0);
  gaze.best_gaze = 2;
  EXPECT_FLOAT_EQ(at(resting_weights(gaze), "gaze_right"), 1.0f);  // toward the lesion
  gaze.gaze_to = Side::left;
  EXPECT_FLOAT_EQ(at(resting_weights(gaze), "gaze_left"), 1.0f);
}

}  // namespace
}  // namespace touchshell::patient
