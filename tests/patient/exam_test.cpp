// The stroke exam's pure parts: each command's face, normal against a left palsy (central 2
// and 3, and Bell's), whether the patient obeys, the visual fields' answers and the
// aphasia's words.
#include "touchshell/patient/exam.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <set>
#include <sstream>

#include "patient_testing.h"

#include "touchshell/patient/patient.h"

namespace touchshell::patient {
namespace {

using face::left_palsy;
float at(const render::MorphWeights& w, const std::string& name) { return face::weight(w, name); }

TEST(ExamCommands, EachHasItsIdAndWords) {
  std::set<std::string> ids;
  for (const ExamCommandInfo& c : exam_commands()) {
    EXPECT_TRUE(ids.insert(c.id).second) << c.id;
    EXPECT_EQ(exam_command_from_id(c.id), c.command);
    EXPECT_STRNE(c.words, "");
  }
  EXPECT_EQ(ids.size(), 9u);
  EXPECT_FALSE(exam_command_from_id("wink"));
}

TEST(CommandWeights, AGrimaceAndACheekPuffAreAsymmetricOnlyOnTheWeakSide) {
  const auto teeth = [](const Findings& f) { return command_weights(ExamCommand::show_teeth, f); };
  const auto normal = teeth(Findings{});
  for (const char* shape : {"smile", "lip_upper_up", "lips_wide"}) {
    EXPECT_GT(at(normal, std::string(shape) + "_L"), 0.5f) << shape;
    EXPECT_FLOAT_EQ(at(normal, std::string(shape) + "_L"), at(normal, std::string(shape) + "_R")) << shape;
  }
  EXPECT_LT(at(teeth(left_palsy(2)), "smile_L"), 0.5f * at(teeth(left_palsy(2)), "smile_R"));
  EXPECT_EQ(at(teeth(left_palsy(3)), "smile_L"), 0.0f);
  EXPECT_FLOAT_EQ(at(teeth(left_palsy(3)), "smile_R"), 1.0f);
  EXPECT_EQ(at(teeth(left_palsy(3, Palsy::peripheral)), "smile_L"), 0.0f);
  // The cheek puff: full on both sides, no leak; on the weak side less air and a leaking corner.
  const auto puff = [](const Findings& f) { return command_weights(ExamCommand::puff_cheeks, f); };
  EXPECT_FLOAT_EQ(at(puff(Findings{}), "cheek_puff_L"), at(puff(Findings{}), "cheek_puff_R"));
  EXPECT_EQ(at(puff(Findings{}), "lip_lower_down_L"), 0.0f);
  for (int grade : {2, 3}) {
    SCOPED_TRACE(grade);
    const auto w = puff(left_palsy(grade));
    EXPECT_LT(at(w, "cheek_puff_L"), 0.5f * at(w, "cheek_puff_R"));
    EXPECT_GT(at(w, "lip_lower_down_L"), 0.3f);  // air leaks at the weak corner
    EXPECT_EQ(at(w, "lip_lower_down_R"), 0.0f);
  }
}

TEST(CommandWeights, TheEyeClosesIncompletelyOnlyAtGradeThreeAndInBellsPalsy) {
  const auto close = [](const Findings& f) { return command_weights(ExamCommand::close_eyes_tightly, f); };
  for (const auto& [name, f, complete] : std::vector<std::tuple<std::string, Findings, bool>>{
           {"normal", Findings{}, true},
           {"central 1", left_palsy(1), true},
           {"central 2", left_palsy(2), true},
           {"central 3", left_palsy(3), false},
           {"Bell's 2", left_palsy(2, Palsy::peripheral), false},
           {"Bell's 3", left_palsy(3, Palsy::peripheral), false}}) {
    SCOPED_TRACE(name);
    const auto w = close(f);
    EXPECT_FLOAT_EQ(at(w, "eyelid_upper_R"), 1.0f);
    if (complete) {
      EXPECT_FLOAT_EQ(at(w, "eyelid_upper_L"), 1.0f);
      EXPECT_EQ(at(w, "gaze_up"), 0.0f);
    } else {
      EXPECT_LT(at(w, "eyelid_upper_L"), 0.8f);
      EXPECT_GT(at(w, "gaze_up"), 0.5f);  // Bell's phenomenon: the eyeball rolls up behind the open lid
    }
  }
  // The brows: a central palsy spares the forehead below 3; Bell's takes it.
  const auto brows = [](const Findings& f) { return command_weights(ExamCommand::raise_eyebrows, f); };
  EXPECT_FLOAT_EQ(at(brows(left_palsy(2)), "brow_raise_L"), at(brows(left_palsy(2)), "brow_raise_R"));
  EXPECT_LT(at(brows(left_palsy(3)), "brow_raise_L"), 0.5f * at(brows(left_palsy(3)), "brow_raise_R"));
  EXPECT_LT(at(brows(left_palsy(2, Palsy::peripheral)), "brow_raise_L"), 0.5f * at(brows(left_palsy(2, Palsy::peripheral)), "brow_raise_R"));
}

TEST(CommandWeights, TheTonguePointsToTheWeakSideWithADeviation) {
  Findings f = left_palsy(2);
  EXPECT_EQ(at(command_weights(ExamCommand::stick_out_tongue, f), "tongue_left"), 0.0f);
  f.tongue_deviation = true;
  auto w = command_weights(ExamCommand::stick_out_tongue, f);
  EXPECT_FLOAT_EQ(at(w, "tongue_out"), 1.0f);
  EXPECT_FLOAT_EQ(at(w, "tongue_left"), 1.0f);
  EXPECT_EQ(at(w, "tongue_right"), 0.0f);
  f.affected = Side::right;
  EXPECT_FLOAT_EQ(at(command_weights(ExamCommand::stick_out_tongue, f), "tongue_right"), 1.0f);
  f.mode = Mode::normal;
  EXPECT_EQ(at(command_weights(ExamCommand::stick_out_tongue, f), "tongue_right"), 0.0f);
}

TEST(CommandWeights, APenLightConstrictsEachPupilAsItReacts) {
  Findings f;
  f.mode = Mode::neurological;
  auto w = command_weights(ExamCommand::pen_light_left, f);
  EXPECT_GT(at(w, "pupil_constrict_L"), 0.8f);  // direct
  EXPECT_FLOAT_EQ(at(w, "pupil_constrict_R"), at(w, "pupil_constrict_L"));  // consensual
  f.pupil_left.reaction = PupilReaction::fixed;
  f.pupil_right.reaction = PupilReaction::sluggish;
  w = command_weights(ExamCommand::pen_light_left, f);
  EXPECT_EQ(at(w, "pupil_constrict_L"), 0.0f);
  EXPECT_GT(at(w, "pupil_constrict_R"), 0.2f);
  EXPECT_LT(at(w, "pupil_constrict_R"), 0.5f);
  f.consciousness = 3;  // a reflex: the unresponsive patient's pupils react too
  EXPECT_EQ(refusal(ExamCommand::pen_light_right, f), "");
}

TEST(Refusal, FollowsConsciousnessCommandsAndLanguage) {
  Findings f;
  f.mode = Mode::neurological;
  for (const ExamCommandInfo& c : exam_commands()) EXPECT_EQ(refusal(c.command, f), "") << c.id;
  f.commands = 1;  // the eye command only
  EXPECT_EQ(refusal(ExamCommand::close_eyes_tightly, f), "");
  EXPECT_EQ(refusal(ExamCommand::show_teeth, f), "not_understood");
  EXPECT_EQ(refusal(ExamCommand::fingers_left, f), "");  // a question, answered in words
  f.commands = 2;
  EXPECT_EQ(refusal(ExamCommand::close_eyes_tightly, f), "not_understood");
  f.commands = 0;
  f.consciousness = 2;
  EXPECT_EQ(refusal(ExamCommand::raise_eyebrows, f), "unroused");
  f.consciousness = 3;
  EXPECT_EQ(refusal(ExamCommand::fingers_right, f), "unresponsive");
  f.consciousness = 0;
  f.language = 3;
  EXPECT_EQ(refusal(ExamCommand::raise_eyebrows, f), "not_understood");
  EXPECT_EQ(refusal(ExamCommand::fingers_right, f), "mute");
  f.mode = Mode::normal;  // the findings do nothing
  EXPECT_EQ(refusal(ExamCommand::raise_eyebrows, f), "");
}

TEST(FingersAnswer, FollowsTheVisualFieldsOnTheAffectedSide) {
  Findings f;
  f.mode = Mode::neurological;
  f.affected = Side::left;
  EXPECT_EQ(fingers_answer(Side::left, f), "fingers_seen");
  f.visual_fields = 1;
  EXPECT_EQ(fingers_answer(Side::left, f), "fingers_unsure");
  EXPECT_EQ(fingers_answer(Side::right, f), "fingers_seen");
  f.visual_fields = 2;
  EXPECT_EQ(fingers_answer(Side::left, f), "fingers_unseen");
  EXPECT_EQ(fingers_answer(Side::right, f), "fingers_seen");
  f.visual_fields = 3;
  EXPECT_EQ(fingers_answer(Side::right, f), "fingers_unseen");
  for (const char* id : {"fingers_seen", "fingers_unsure", "fingers_unseen"}) EXPECT_TRUE(default_lines().exam.contains(id)) << id;
}

// A line's words, without the word-finding pauses.
std::vector<std::string> words(const std::string& line) {
  std::vector<std::string> out;
  std::istringstream in(line);
  for (std::string w; in >> w;) {
    if (w != "um...") out.push_back(w);
  }
  return out;
}

TEST(Aphasia, GradeTwoChangesAtLeastAThirdOfTheWordsReproduciblyBySeed) {
  const PatientLines lines = default_lines();
  std::vector<std::string> all;
  for (const auto& [id, text] : lines.named) all.push_back(text);
  for (const auto& [region, text] : lines.touched) all.push_back(text);
  for (const std::string& line : all) {
    SCOPED_TRACE(line);
    EXPECT_EQ(aphasic(line, 0, 1), line);
    EXPECT_EQ(aphasic(line, 3, 1), "");  // mute
    std::set<std::string> versions;
    for (uint64_t seed = 1; seed <= 20; ++seed) {
      const std::string said = aphasic(line, 2, seed);
      EXPECT_EQ(said, aphasic(line, 2, seed));  // the same seed, the same words
      versions.insert(said);
      const auto a = words(line), b = words(said);
      ASSERT_EQ(a.size(), b.size()) << said;
      size_t changed = 0;
      for (size_t i = 0; i < a.size(); ++i) changed += a[i] != b[i];
      EXPECT_GE(3 * changed, a.size()) << said;
      const std::string mild = aphasic(line, 1, seed);
      size_t mild_changed = 0;
      const auto c = words(mild);
      ASSERT_EQ(a.size(), c.size()) << mild;
      for (size_t i = 0; i < a.size(); ++i) mild_changed += a[i] != c[i];
      EXPECT_GE(mild_changed, 1u) << mild;
      EXPECT_LT(mild_changed, changed + 1) << mild;
    }
    EXPECT_GT(versions.size(), 1u);  // seeds differ
  }
  const std::string pain = lines.named.at("pain");
  std::printf("aphasia, seed 1: \"%s\" -> 1: \"%s\", 2: \"%s\"\n", pain.c_str(), aphasic(pain, 1, 1).c_str(), aphasic(pain, 2, 1).c_str());
}

}  // namespace
}  // namespace touchshell::patient
