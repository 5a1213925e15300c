// The exam on the patient: commands obeyed or not and the face they make, consciousness
// gating the answers, the orientation questions, aphasia on every utterance, blinking
// (spontaneous and corneal) and the idle eye movements.
#include <gtest/gtest.h>

#include <cstdio>

#include "touchshell/patient/patient.h"
#include "patient_testing.h"
#include "touchshell/render/head_generator.h"

namespace touchshell::patient {
namespace {

constexpr Nanoseconds kS = 1'000'000'000, kMs = 1'000'000;

const render::HeadContent& head() { return face::default_head(); }

using face::Recorder;

PatientOptions still() {
  PatientOptions o;
  o.idle_life = false;
  return o;
}

Findings neurological() {
  Findings f;
  f.mode = Mode::neurological;
  f.affected = Side::left;
  return f;
}

float at(const render::MorphWeights& w, const std::string& name) { return face::weight(w, name); }

TouchInput down(uint32_t id, Region r, Nanoseconds t) { return {id, TouchPhase::down, t, Eigen::Vector3f::Zero(), r}; }

// `times` touches on `region` a second apart from `from`, each stimulus closed.
void touch_repeatedly(Patient& p, int times, Region region, Nanoseconds from) {
  for (int k = 0; k < times; ++k) {
    p.touch(down(static_cast<uint32_t>(k + 1), region, from + k * kS));
    p.tick(from + k * kS + 500 * kMs);
  }
}

TEST(PatientExam, ACommandIsObeyedAsTheFindingsAllowAndTheEventSaysSo) {
  Recorder rec;
  Patient p(still(), head(), nullptr, nullptr, &rec.bus);
  Findings f = neurological();
  f.facial_palsy = 2;
  ASSERT_TRUE(p.set_findings(f, 0));
  ASSERT_TRUE(p.command(ExamCommand::show_teeth, kS));
  const auto held = p.weights(kS + kS);  // past the attack, within the hold
  EXPECT_FLOAT_EQ(at(held, "smile_R"), 1.0f);
  EXPECT_LT(at(held, "smile_L"), 0.5f);
  EXPECT_GT(at(held, "lip_upper_up_R"), 0.8f);
  EXPECT_EQ(rec.of(PatientEvent::Kind::command_given).back().text, "show_teeth");
  EXPECT_EQ(rec.of(PatientEvent::Kind::command_given).back().reason, "obeyed");
  EXPECT_EQ(at(p.weights(10 * kS), "smile_R"), 0.0f);  // over
  // Not understood (1c = 2): the face stays, the log says why.
  f.commands = 2;
  ASSERT_TRUE(p.set_findings(f, 11 * kS));
  ASSERT_TRUE(p.command(ExamCommand::show_teeth, 12 * kS));
  EXPECT_EQ(rec.of(PatientEvent::Kind::command_given).back().reason, "not_understood");
  EXPECT_EQ(at(p.weights(13 * kS), "smile_R"), 0.0f);
}

TEST(PatientExam, TheFingerCountIsAnsweredByTheVisualFields) {
  Recorder rec;
  Patient p(still(), head(), nullptr, nullptr, &rec.bus);
  Findings f = neurological();
  f.visual_fields = 2;
  ASSERT_TRUE(p.set_findings(f, 0));
  const PatientLines lines = default_lines();
  ASSERT_TRUE(p.command(ExamCommand::fingers_left, kS));
  EXPECT_EQ(rec.of(PatientEvent::Kind::response_started).back().text, lines.exam.at("fingers_unseen"));
  ASSERT_TRUE(p.command(ExamCommand::fingers_right, 5 * kS));
  EXPECT_EQ(rec.of(PatientEvent::Kind::response_started).back().text, lines.exam.at("fingers_seen"));
}

TEST(PatientExam, ObtundedAnswersOnlyToRepeatedTouchAndDrowsyAnswersLate) {
  const PatientLines lines = default_lines();
  {
    Recorder rec;
    Patient p(still(), head(), nullptr, nullptr, &rec.bus);
    Findings f = neurological();
    f.consciousness = 2;
    ASSERT_TRUE(p.set_findings(f, 0));
    EXPECT_GT(at(p.weights(kS), "eyelid_upper_L"), 0.8f);  // the eyes are closed
    touch_repeatedly(p, 3, Region::cheek_right, kS);
    const auto touched = rec.of(PatientEvent::Kind::touched);
    ASSERT_EQ(touched.size(), 3u);
    EXPECT_EQ(touched[0].reason, "unroused");
    EXPECT_EQ(touched[1].reason, "unroused");
    EXPECT_EQ(touched[2].reason, "named");  // the third touch within the window rouses
    EXPECT_EQ(touched[2].text, lines.touched.at(Region::cheek_right));
    EXPECT_LT(at(p.weights(3 * kS + 600 * kMs), "eyelid_upper_L"), 0.3f);  // roused, the eyes open
    EXPECT_GT(at(p.weights(10 * kS), "eyelid_upper_L"), 0.8f);             // and close again
  }
  {
    Recorder rec;
    Patient p(still(), head(), nullptr, nullptr, &rec.bus);
    Findings f = neurological();
    f.consciousness = 3;
    ASSERT_TRUE(p.set_findings(f, 0));
    touch_repeatedly(p, 4, Region::cheek_right, kS);
    for (const auto& e : rec.of(PatientEvent::Kind::touched)) EXPECT_EQ(e.reason, "unresponsive");
    EXPECT_FALSE(p.say("greeting", 10 * kS));  // the instructor is told, not obeyed
  }
  {
    Recorder rec;
    Patient p(still(), head(), nullptr, nullptr, &rec.bus);
    Findings f = neurological();
    f.consciousness = 1;
    ASSERT_TRUE(p.set_findings(f, 0));
    p.touch(down(1, Region::cheek_right, kS));
    p.tick(kS + 600 * kMs);
    EXPECT_TRUE(rec.of(PatientEvent::Kind::touched).empty());  // not yet: drowsy answers are slow
    p.tick(kS + 1600 * kMs);
    ASSERT_EQ(rec.of(PatientEvent::Kind::touched).size(), 1u);
    EXPECT_EQ(rec.of(PatientEvent::Kind::touched)[0].reason, "named");
  }
}

TEST(PatientExam, TheQuestionsAreAnsweredWrongByGrade) {
  const PatientLines lines = default_lines();
  for (int grade : {0, 1, 2}) {
    SCOPED_TRACE(grade);
    Recorder rec;
    Patient p(still(), head(), nullptr, nullptr, &rec.bus);
    Findings f = neurological();
    f.questions = grade;
    ASSERT_TRUE(p.set_findings(f, 0));
    ASSERT_TRUE(p.say("month", kS));
    ASSERT_TRUE(p.say("age", 5 * kS));
    const auto said = rec.of(PatientEvent::Kind::response_started);
    ASSERT_EQ(said.size(), 2u);
    EXPECT_EQ(said[0].text, grade >= 1 ? lines.exam.at("month_wrong") : lines.named.at("month"));
    EXPECT_EQ(said[1].text, grade >= 2 ? lines.exam.at("age_wrong") : lines.named.at("age"));
  }
}

TEST(PatientExam, AphasiaChangesWhatIsSaidAndAMutePatientSaysNothing) {
  const PatientLines lines = default_lines();
  Recorder rec;
  Patient p(still(), head(), nullptr, nullptr, &rec.bus);
  Findings f = neurological();
  f.language = 2;
  ASSERT_TRUE(p.set_findings(f, 0));
  p.touch(down(1, Region::cheek_right, kS));
  p.tick(2 * kS);
  const auto touched = rec.of(PatientEvent::Kind::touched);
  ASSERT_EQ(touched.size(), 1u);
  EXPECT_EQ(touched[0].reason, "named");
  EXPECT_NE(touched[0].text, lines.touched.at(Region::cheek_right));
  EXPECT_EQ(touched[0].text, aphasic(lines.touched.at(Region::cheek_right), 2, PatientOptions{}.seed + 0));
  ASSERT_TRUE(p.say("greeting", 5 * kS));
  EXPECT_NE(rec.of(PatientEvent::Kind::response_started).back().text, lines.named.at("greeting"));
  f.language = 3;
  ASSERT_TRUE(p.set_findings(f, 8 * kS));
  p.touch(down(2, Region::cheek_left, 9 * kS));
  p.tick(10 * kS);
  EXPECT_EQ(rec.of(PatientEvent::Kind::touched).back().reason, "mute");
  EXPECT_EQ(rec.of(PatientEvent::Kind::touched).back().text, "");
  EXPECT_FALSE(p.say("greeting", 11 * kS));
}

// The blinks in `seconds` from `from`: the times the left lid closes past 0.9 from below.
int blinks(const Patient& p, Nanoseconds from, double seconds, const char* lid = "eyelid_upper_L") {
  int count = 0;
  bool shut = false;
  for (Nanoseconds t = from; t < from + static_cast<Nanoseconds>(seconds * 1e9); t += 10 * kMs) {
    const bool now = at(p.weights(t), lid) > 0.9f;
    count += now && !shut;
    shut = now;
  }
  return count;
}

TEST(PatientExam, BlinksAboutFifteenTimesAMinuteFewerWhenDrowsyAndATouchOnTheEyeBlinksBoth) {
  Patient awake({}, head(), nullptr, nullptr, nullptr);
  const int alert = blinks(awake, 0, 60);
  EXPECT_GE(alert, 12);
  EXPECT_LE(alert, 18);
  Patient sleepy({}, head(), nullptr, nullptr, nullptr);
  Findings f = neurological();
  f.consciousness = 1;
  ASSERT_TRUE(sleepy.set_findings(f, 0));
  const int drowsy = blinks(sleepy, kS, 60);
  std::printf("blinks in a minute: %d alert, %d drowsy\n", alert, drowsy);
  EXPECT_GE(drowsy, 5);
  EXPECT_LE(drowsy, 11);
  // The corneal reflex: both lids, each as far as its muscle goes.
  Patient p(still(), head(), nullptr, nullptr, nullptr);
  EXPECT_EQ(blinks(p, 0, 10), 0);  // no spontaneous ones with idle life off
  p.touch(down(1, Region::eye_left, kS));
  EXPECT_GT(at(p.weights(kS + 80 * kMs), "eyelid_upper_L"), 0.95f);
  EXPECT_GT(at(p.weights(kS + 80 * kMs), "eyelid_upper_R"), 0.95f);
  EXPECT_LT(at(p.weights(kS + 400 * kMs), "eyelid_upper_L"), 0.05f);
  Findings palsy = neurological();
  palsy.facial_palsy = 3;
  ASSERT_TRUE(p.set_findings(palsy, 2 * kS));
  p.touch(down(2, Region::eye_right, 5 * kS));
  EXPECT_LT(at(p.weights(5 * kS + 80 * kMs), "eyelid_upper_L"), 0.7f);  // the weak lid closes part way
  EXPECT_GT(at(p.weights(5 * kS + 80 * kMs), "eyelid_upper_R"), 0.95f);
  // Not felt, no reflex.
  Findings numb = neurological();
  numb.sensory = 2;
  ASSERT_TRUE(p.set_findings(numb, 6 * kS));
  p.touch({3, TouchPhase::down, 9 * kS, Eigen::Vector3f::Zero(), Region::eye_left});
  EXPECT_LT(at(p.weights(9 * kS + 80 * kMs), "eyelid_upper_R"), 0.05f);
}

TEST(PatientExam, TheEyesMoveALittleAndThePatientBreathesBetweenCommandsAndNotAtAllWithIdleLifeOff) {
  Patient p({}, head(), nullptr, nullptr, nullptr);
  float most = 0, least = 1, breath_most = 0, breath_least = 1;
  for (Nanoseconds t = 0; t < 20 * kS; t += 100 * kMs) {
    const auto w = p.weights(t);
    const float g = at(w, "gaze_left") - at(w, "gaze_right");
    most = std::max(most, g);
    least = std::min(least, g);
    EXPECT_LE(std::abs(g), 0.08f);
    breath_most = std::max(breath_most, at(w, "nose_wrinkle"));
    breath_least = std::min(breath_least, at(w, "nose_wrinkle"));
  }
  EXPECT_GT(most - least, 0.04f);  // never frozen
  EXPECT_GT(breath_most - breath_least, 0.07f);  // breathing
  EXPECT_LE(breath_most, 0.08f);                 // and no more than that
  Patient q(still(), head(), nullptr, nullptr, nullptr);
  EXPECT_EQ(at(q.weights(7 * kS), "gaze_left") + at(q.weights(7 * kS), "gaze_right"), 0.0f);
  EXPECT_EQ(at(q.weights(2 * kS), "nose_wrinkle"), 0.0f);
}

TEST(PatientExam, TheEyesFollowATargetWithin200MsAndStopAtTheMidlineTowardTheWeakSideWithGazeTwo) {
  Patient p(still(), head(), nullptr, nullptr, nullptr);
  const auto gaze = [&](Nanoseconds t) { const auto w = p.weights(t); return at(w, "gaze_left") - at(w, "gaze_right"); };  // + the patient's left
  const double full = PatientOptions{}.full_gaze_mm;
  p.look_at(face::skin_at(45, -20), kS);  // to the patient's left
  EXPECT_GT(gaze(kS + 200 * kMs), 0.9 * 45 / full);
  EXPECT_LT(gaze(kS + 200 * kMs), 1.05 * 45 / full);
  p.look_at(face::skin_at(-45, -20), 2 * kS);  // across to the right
  EXPECT_LT(gaze(2 * kS + 200 * kMs), -0.9 * 45 / full);
  p.look_at(std::nullopt, 3 * kS);
  EXPECT_EQ(gaze(4 * kS), 0.0f);  // back at rest
  // A left gaze palsy of 2: the eyes rest turned right and follow only up to the midline.
  Findings f = neurological();
  f.best_gaze = 2;
  ASSERT_TRUE(p.set_findings(f, 5 * kS));
  EXPECT_LT(gaze(7 * kS), -0.9f);  // forced deviation toward the lesion
  p.look_at(face::skin_at(45, -20), 8 * kS);
  EXPECT_NEAR(gaze(8 * kS + 200 * kMs), 0.0f, 0.02f);
  p.look_at(face::skin_at(-45, -20), 9 * kS);
  EXPECT_LT(gaze(9 * kS + 200 * kMs), -0.9 * 45 / full);
  f.best_gaze = 1;  // partial: half way toward the weak side
  ASSERT_TRUE(p.set_findings(f, 10 * kS));
  p.look_at(face::skin_at(60, -20), 11 * kS);
  EXPECT_NEAR(gaze(11 * kS + 300 * kMs), 0.5f, 0.02f);
  // No new point for 3 s: back to rest.
  EXPECT_LT(gaze(15 * kS), 0.0f);
}

TEST(PatientExam, APenLightConstrictsBothPupilsAsEachReacts) {
  Patient p(still(), head(), nullptr, nullptr, nullptr);
  Findings f = neurological();
  f.pupil_left = {PupilSize::dilated, PupilReaction::fixed};  // a blown left pupil
  ASSERT_TRUE(p.set_findings(f, 0));
  EXPECT_FLOAT_EQ(at(p.weights(kS), "pupil_dilate_L"), 1.0f);
  EXPECT_EQ(at(p.weights(kS), "pupil_dilate_R"), 0.0f);
  ASSERT_TRUE(p.command(ExamCommand::pen_light_left, 2 * kS));
  const auto lit = p.weights(3 * kS);
  EXPECT_EQ(at(lit, "pupil_constrict_L"), 0.0f);  // fixed: no direct reaction
  EXPECT_GT(at(lit, "pupil_constrict_R"), 0.8f);  // the right reacts consensually
  f.pupil_right.reaction = PupilReaction::sluggish;
  ASSERT_TRUE(p.set_findings(f, 6 * kS));
  ASSERT_TRUE(p.command(ExamCommand::pen_light_right, 7 * kS));
  EXPECT_NEAR(at(p.weights(8 * kS), "pupil_constrict_R"), 0.35f, 0.01f);
}

}  // namespace
}  // namespace touchshell::patient
