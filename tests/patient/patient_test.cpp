// The patient's behaviour: answers to touches by region and mode, repeats held back, the
// drags that move the lips and lids, the blend between modes, the actions under a palsy, and
// its events.
#include "touchshell/patient/patient.h"

#include <gtest/gtest.h>

#include "patient_testing.h"
#include "touchshell/render/head_generator.h"

namespace touchshell::patient {
namespace {

constexpr Nanoseconds kS = 1'000'000'000;

const render::HeadContent& head() { return face::default_head(); }
using face::skin_at;

using face::Events;
using face::of_kind;
using face::Recorder;

TouchInput down(uint32_t id, Region r, Nanoseconds t, Eigen::Vector3f at = Eigen::Vector3f::Zero()) { return {id, TouchPhase::down, t, at, r}; }

// A touch down, and the stimulus it starts closed (answered) once its window has passed.
void touch_alone(Patient& p, const TouchInput& t) {
  p.touch(t);
  p.tick(t.t + static_cast<Nanoseconds>(PatientOptions{}.stimulus_s * 1e9));
}

// A touch down on the skin at face coordinates (x, y), with the region there.
TouchInput down_at(uint32_t id, double x, double y, Nanoseconds t) { return down(id, region_at_face(x, y), t, skin_at(x, y)); }

TEST(Patient, NamesEachRegionOnceAndHoldsBackRepeats) {
  Recorder rec;
  Patient p({}, head(), nullptr, nullptr, &rec.bus);
  const PatientLines lines = default_lines();
  Nanoseconds t = kS;
  for (Region r : {Region::forehead, Region::chin, Region::eye_left, Region::eye_right, Region::cheek_left, Region::cheek_right, Region::nose,
                   Region::lip_upper, Region::lip_lower}) {
    touch_alone(p, down(static_cast<uint32_t>(r), r, t));
    t += kS;
  }
  const auto said = rec.of(PatientEvent::Kind::response_started);
  ASSERT_EQ(said.size(), 9u);
  EXPECT_EQ(said[0].text, "That's my forehead.");
  EXPECT_EQ(said[4].text, lines.touched.at(Region::cheek_left));
  // Answered when the stimulus closes, not before: a second finger may still join it.
  p.touch(down(99, Region::forehead, t + 4 * kS));
  EXPECT_EQ(rec.of(PatientEvent::Kind::touched).size(), 9u);
  p.tick(t + 4 * kS + kS / 5);
  EXPECT_EQ(rec.of(PatientEvent::Kind::touched).size(), 9u);
  p.tick(t + 4 * kS + 3 * kS / 10);
  EXPECT_EQ(rec.of(PatientEvent::Kind::touched).back().reason, "named");
  t += 5 * kS;
  // The same region again within repeat_s: no answer; after it: answered.
  touch_alone(p, down(100, Region::lip_lower, t));
  touch_alone(p, down(101, Region::lip_lower, t + kS));  // named a second ago
  EXPECT_EQ(rec.of(PatientEvent::Kind::touched).back().reason, "repeat");
  touch_alone(p, down(102, Region::lip_lower, t + 5 * kS));
  EXPECT_EQ(rec.of(PatientEvent::Kind::touched).back().reason, "named");
  // A finger held and moving says nothing more.
  const size_t before = rec.events.size();
  p.touch({102, TouchPhase::move, t + 6 * kS, Eigen::Vector3f(1, 0, 0), Region::lip_lower});
  p.tick(t + 7 * kS);
  EXPECT_EQ(rec.events.size(), before);
  touch_alone(p, down(103, Region::none, t + 8 * kS));
  EXPECT_EQ(rec.of(PatientEvent::Kind::touched).back().reason, "no_line");
}

// Where the exam touches, on each side: x toward the patient's left (face coordinates).
struct ExamSpot {
  const char* name;
  double x, y;
};
constexpr ExamSpot kExamSpots[] = {{"forehead", 20, 45}, {"upper lip", 10, -65}, {"chin", 12, -110}, {"cheek", 55, -40}};

TEST(Patient, SensoryLossFollowsTheSideOfTheFaceNotTheRegionsName) {
  const PatientLines lines = default_lines();
  for (int sensory : {1, 2}) {
    SCOPED_TRACE(sensory);
    Recorder rec;
    Patient p({}, head(), nullptr, nullptr, &rec.bus);
    Findings f;
    f.mode = Mode::neurological;
    f.affected = Side::left;
    f.sensory = sensory;
    ASSERT_TRUE(p.set_findings(f, 0));
    Nanoseconds t = kS;
    uint32_t id = 1;
    for (const ExamSpot& spot : kExamSpots) {
      SCOPED_TRACE(spot.name);
      for (double side : {1.0, -1.0}) {  // the left (affected), then the right
        const TouchInput touch = down_at(id++, side * spot.x, spot.y, t);
        touch_alone(p, touch);
        t += 4 * kS;  // past repeat_s: the same midline region on the other side is named again
        const PatientEvent e = rec.of(PatientEvent::Kind::touched).back();
        EXPECT_EQ(e.side, side > 0 ? 1 : -1);
        if (side > 0) {
          EXPECT_EQ(e.reason, sensory == 1 ? "dull" : "no_sensation");
          EXPECT_EQ(e.text, sensory == 1 ? lines.dull : "");
        } else {
          EXPECT_EQ(e.reason, "named");
          EXPECT_EQ(e.text, lines.touched.at(touch.region));
        }
      }
    }
    // On the midline itself: felt, on neither side.
    touch_alone(p, down_at(id++, 0, 45, t));
    EXPECT_EQ(rec.of(PatientEvent::Kind::touched).back().side, 0);
    EXPECT_EQ(rec.of(PatientEvent::Kind::touched).back().reason, "named");
    // Silence says why: sensory loss, not a repeat or speech.
    EXPECT_EQ(rec.of(PatientEvent::Kind::response_started).size(), sensory == 1 ? 9u : 5u);
  }
  // In normal mode, the same findings do nothing: both are named.
  Recorder rec;
  Patient p({}, head(), nullptr, nullptr, &rec.bus);
  Findings f;
  f.sensory = 2;
  ASSERT_TRUE(p.set_findings(f, 0));
  touch_alone(p, down_at(1, 55, -40, kS));
  EXPECT_EQ(rec.of(PatientEvent::Kind::touched).back().reason, "named");
}

TEST(Patient, TouchesWithin300MsAreOneStimulusAnsweredAboutBoth) {
  const auto both_cheeks = [](const Findings& f, Nanoseconds apart) {
    Recorder rec;
    Patient p({}, head(), nullptr, nullptr, &rec.bus);
    EXPECT_TRUE(p.set_findings(f, 0));
    p.touch(down_at(1, 55, -40, kS));
    p.touch(down_at(2, -55, -40, kS + apart));
    p.tick(3 * kS);
    return rec.events;
  };
  Findings healthy;
  {
    const Events rec = both_cheeks(healthy, 150'000'000);
    const auto touched = of_kind(rec, PatientEvent::Kind::touched);
    const auto said = of_kind(rec, PatientEvent::Kind::response_started);
    ASSERT_EQ(touched.size(), 2u);
    ASSERT_EQ(said.size(), 1u);
    EXPECT_EQ(said[0].text, "You're touching both my cheeks.");
    EXPECT_EQ(touched[0].stimulus, touched[1].stimulus);  // one stimulus in the log
    EXPECT_EQ(said[0].stimulus, touched[0].stimulus);
    EXPECT_EQ(touched[0].reason, "named");
    EXPECT_EQ(touched[1].reason, "named");
  }
  {
    // Further apart than the window: two stimuli, each answered.
    const Events rec = both_cheeks(healthy, 450'000'000);
    const auto said = of_kind(rec, PatientEvent::Kind::response_started);
    ASSERT_EQ(said.size(), 2u);
    EXPECT_EQ(said[0].text, "You're touching my left cheek.");
    EXPECT_EQ(said[1].text, "You're touching my right cheek.");
    EXPECT_NE(said[0].stimulus, said[1].stimulus);
  }
  Findings f;
  f.mode = Mode::neurological;
  f.affected = Side::left;
  f.extinction = 1;
  {
    // Extinction: the left touch is lost under double stimulation, named alone.
    const Events rec = both_cheeks(f, 150'000'000);
    const auto touched = of_kind(rec, PatientEvent::Kind::touched);
    ASSERT_EQ(touched.size(), 2u);
    EXPECT_EQ(touched[0].reason, "extinguished");
    EXPECT_EQ(of_kind(rec, PatientEvent::Kind::response_started).at(0).text, "You're touching my right cheek.");
    Recorder alone;
    Patient p({}, head(), nullptr, nullptr, &alone.bus);
    ASSERT_TRUE(p.set_findings(f, 0));
    touch_alone(p, down_at(1, 55, -40, kS));
    EXPECT_EQ(alone.of(PatientEvent::Kind::touched).back().reason, "named");
    f.extinction = 2;  // profound inattention: the left is ignored even alone
    ASSERT_TRUE(p.set_findings(f, 2 * kS));
    touch_alone(p, down_at(2, 55, -40, 6 * kS));
    EXPECT_EQ(alone.of(PatientEvent::Kind::touched).back().reason, "inattention");
  }
  {
    // A dull side under double stimulation: both named, the dull one said.
    f.extinction = 0;
    f.sensory = 1;
    const Events rec = both_cheeks(f, 100'000'000);
    EXPECT_EQ(of_kind(rec, PatientEvent::Kind::response_started).at(0).text, "You're touching both my cheeks. It feels duller on the left.");
    // Two places that are no pair.
    Recorder two;
    Patient p({}, head(), nullptr, nullptr, &two.bus);
    p.touch(down_at(1, 20, 45, kS));
    p.touch(down_at(2, 0, -110, kS + kS / 10));
    p.tick(2 * kS);
    EXPECT_EQ(two.of(PatientEvent::Kind::response_started).at(0).text, "You're touching my forehead and my chin.");
  }
}

TEST(Patient, TwoFingersSpreadTheLipsInProportionAndReleaseBackToZero) {
  Patient p({}, head(), nullptr, nullptr, nullptr);
  const render::FaceLayout& L = render::default_face_layout();
  const Eigen::Vector3f upper = skin_at(0, L.mouth_y + 3), lower = skin_at(0, L.mouth_y - 3);
  p.touch(down(1, Region::lip_upper, kS, upper));
  p.touch(down(2, Region::lip_lower, kS, lower));
  std::vector<float> up_weights, down_weights;
  for (float mm : {1.0f, 2.0f, 3.0f}) {
    p.touch({1, TouchPhase::move, kS, upper + Eigen::Vector3f(0, mm, 0), Region::lip_upper});  // +y is up in the content frame
    p.touch({2, TouchPhase::move, kS, lower - Eigen::Vector3f(0, mm, 0), Region::lip_lower});
    const auto w = p.weights(kS);
    up_weights.push_back(w.at("lip_upper_up"));
    down_weights.push_back(w.at("lip_lower_down"));
  }
  for (const auto* v : {&up_weights, &down_weights}) {
    EXPECT_GT((*v)[0], 0.05f);
    EXPECT_NEAR((*v)[1], 2 * (*v)[0], 0.05f);  // in proportion to the spread
    EXPECT_NEAR((*v)[2], 3 * (*v)[0], 0.08f);
  }
  // Moving the wrong way does not close them past rest.
  p.touch({1, TouchPhase::move, kS, upper - Eigen::Vector3f(0, 3, 0), Region::lip_upper});
  EXPECT_FLOAT_EQ(p.weights(kS).at("lip_upper_up"), 0.0f);
  p.touch({1, TouchPhase::move, kS, upper + Eigen::Vector3f(0, 3, 0), Region::lip_upper});
  p.touch({1, TouchPhase::up, kS, upper, Region::lip_upper});
  p.touch({2, TouchPhase::up, kS, lower, Region::lip_lower});
  const float just_released = p.weights(kS + kS / 20).at("lip_upper_up");
  EXPECT_GT(just_released, 0.05f);  // springs back smoothly, not at once
  EXPECT_LT(just_released, up_weights[2]);
  const auto later = p.weights(2 * kS);
  EXPECT_LT(later.count("lip_upper_up") ? later.at("lip_upper_up") : 0.0f, 0.01f);
}

TEST(Patient, AThumbLiftsAClosedLid) {
  Patient p({}, head(), nullptr, nullptr, nullptr);
  ASSERT_TRUE(p.act(Action::close_eyes, 0));
  const render::FaceLayout& L = render::default_face_layout();
  EXPECT_GT(p.weights(kS).at("eyelid_upper_L"), 0.95f);
  const Eigen::Vector3f lid = skin_at(L.eye_x, L.eye_half_height + 1);
  p.touch(down(1, Region::eye_left, kS, lid));
  p.touch({1, TouchPhase::move, kS, lid + Eigen::Vector3f(0, 5, 0), Region::eye_left});
  const auto w = p.weights(kS);
  EXPECT_LT(w.at("eyelid_upper_L"), 0.05f);
  EXPECT_GT(w.at("eyelid_upper_R"), 0.95f);  // the other stays shut
}

TEST(Patient, SwitchingModesBlendsOverHalfASecondAndTheDrooppingFaceStillMoves) {
  Recorder rec;
  Patient p({}, head(), nullptr, nullptr, &rec.bus);
  Findings f;
  f.mode = Mode::neurological;
  f.affected = Side::left;
  f.facial_palsy = 2;
  ASSERT_TRUE(p.set_findings(f, kS));
  ASSERT_EQ(rec.of(PatientEvent::Kind::mode_changed).size(), 1u);
  EXPECT_EQ(rec.of(PatientEvent::Kind::mode_changed)[0].findings, f);
  const float mid = p.weights(kS + kS / 4).at("droop_L"), end = p.weights(kS + kS).at("droop_L");
  EXPECT_GT(mid, 0.1f);
  EXPECT_LT(mid, 0.6f);
  EXPECT_FLOAT_EQ(end, 0.7f);
  // Switching again part way through a blend starts from where the face is: no jump.
  {
    Patient q({}, head(), nullptr, nullptr, nullptr);
    ASSERT_TRUE(q.set_findings(f, kS));
    const float before = q.weights(kS + kS / 4).at("droop_L");
    ASSERT_TRUE(q.set_findings(Findings{}, kS + kS / 4));
    EXPECT_NEAR(q.weights(kS + kS / 4).at("droop_L"), before, 1e-5f);
    EXPECT_LT(q.weights(3 * kS).count("droop_L") ? q.weights(3 * kS).at("droop_L") : 0.0f, 1e-5f);
  }
  // A smile on the drooping face: the left side barely, the right fully.
  ASSERT_TRUE(p.act(Action::happy, 2 * kS));
  const auto smile = p.weights(2 * kS + kS);
  EXPECT_LT(smile.at("smile_L"), 0.4f);
  EXPECT_FLOAT_EQ(smile.at("smile_R"), 1.0f);
  EXPECT_FLOAT_EQ(smile.at("droop_L"), 0.7f);
  // Raising the brows: a central palsy spares the forehead.
  ASSERT_TRUE(p.act(Action::brow_raise, 5 * kS));
  const auto brows = p.weights(5 * kS + kS);
  EXPECT_FLOAT_EQ(brows.at("brow_raise_L"), brows.at("brow_raise_R"));
  f.facial_palsy = 3;
  ASSERT_TRUE(p.set_findings(f, 8 * kS));
  ASSERT_TRUE(p.act(Action::brow_raise, 9 * kS));
  const auto complete = p.weights(10 * kS);
  EXPECT_LT(complete.at("brow_raise_L"), 0.5f * complete.at("brow_raise_R"));
  // Out of range: refused, nothing changed.
  Findings bad = f;
  bad.dysarthria = 5;
  EXPECT_FALSE(p.set_findings(bad, 11 * kS));
  EXPECT_EQ(p.findings(), f);
}

TEST(Patient, NamedLinesAndActions) {
  Recorder rec;
  Patient p({}, head(), nullptr, nullptr, &rec.bus);
  ASSERT_TRUE(p.say("greeting", 0));
  EXPECT_EQ(rec.of(PatientEvent::Kind::response_started).back().text, "Hello. Are you my nurse today?");
  auto missing = p.say("weather", 0);
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().message.find("greeting"), std::string::npos);  // lists the lines
  EXPECT_EQ(action_names().size(), 8u);
  for (const char* a : {"happy", "surprise", "contempt", "anger", "close_eyes", "pupil_dilation", "brow_raise", "tongue_out"}) {
    const auto action = action_from_string(a);
    ASSERT_TRUE(action) << a;
    EXPECT_STREQ(to_string(*action), a);
  }
  ASSERT_TRUE(p.act(Action::tongue_out, kS));
  EXPECT_GT(p.weights(2 * kS).at("tongue_out"), 0.99f);
  EXPECT_EQ(p.weights(10 * kS).count("tongue_out") ? p.weights(10 * kS).at("tongue_out") : 0.0f, 0.0f);  // over
}

TEST(Lines, FromJsonOverridesAndNamesBadKeys) {
  auto l = lines_from_json(R"({"touched": {"forehead": "My head!"}, "repeat_s": 1})");
  ASSERT_TRUE(l) << l.error().message;
  EXPECT_EQ(l->touched.at(Region::forehead), "My head!");
  EXPECT_EQ(l->touched.at(Region::chin), "You're touching my chin.");
  auto both = lines_from_json(R"({"both": "Both {parts}!", "duller": "The {side} is dull."})");
  ASSERT_TRUE(both) << both.error().message;
  EXPECT_EQ(both->both, "Both {parts}!");
  EXPECT_EQ(both->duller, "The {side} is dull.");
  EXPECT_DOUBLE_EQ(l->repeat_s, 1);
  for (const char* bad : {R"({"touched": {"elbow": "x"}})", R"({"dull": 3})", R"({"cannot_feel": "x"})", R"({"volume": 1})", "not json"}) EXPECT_FALSE(lines_from_json(bad)) << bad;
  auto e = lines_from_json(R"({"touched": {"elbow": "x"}})");
  EXPECT_NE(e.error().message.find("elbow"), std::string::npos);
}

TEST(Patient, SpeakingMovesTheMouthAndFinishes) {
  auto speech = Speech::create();
  ASSERT_TRUE(speech) << speech.error().message;
  Recorder rec;
  Patient p({}, head(), speech->get(), nullptr, &rec.bus);
  ASSERT_TRUE(p.say("pain", kS));
  ASSERT_NE(p.utterance(), nullptr);
  const double length = p.utterance()->seconds();
  float most = 0;
  for (double t = 0; t < length; t += 0.01) {
    const auto w = p.weights(kS + static_cast<Nanoseconds>(t * 1e9));
    most = std::max(most, w.count("jaw_open") ? w.at("jaw_open") : 0.0f);
  }
  EXPECT_GT(most, 0.4f);  // the jaw moves while speaking
  EXPECT_TRUE(p.speaking(kS + kS / 10));
  p.tick(kS + static_cast<Nanoseconds>((length + 0.1) * 1e9));
  EXPECT_EQ(rec.of(PatientEvent::Kind::response_finished).size(), 1u);
  // Dysarthria makes the same line longer.
  Findings f;
  f.mode = Mode::neurological;
  f.dysarthria = 2;
  ASSERT_TRUE(p.set_findings(f, 10 * kS));
  ASSERT_TRUE(p.say("pain", 11 * kS));
  EXPECT_GT(p.utterance()->seconds(), 1.3 * length);
  // A complete palsy on the left: the left corner of the mouth stays still while speaking,
  // the right moves as before, and the jaw opens on both.
  f.dysarthria = 0;
  f.facial_palsy = 3;
  f.affected = Side::left;
  ASSERT_TRUE(p.set_findings(f, 20 * kS));
  ASSERT_TRUE(p.say("pain", 21 * kS));
  float left = 0, right = 0, jaw = 0;
  for (double t = 0; t < p.utterance()->seconds(); t += 0.01) {
    auto w = p.weights(21 * kS + static_cast<Nanoseconds>(t * 1e9));
    left = std::max({left, w["lips_wide_L"], w["lips_pucker_L"], w["lip_lower_down_L"]});
    right = std::max({right, w["lips_wide_R"], w["lips_pucker_R"], w["lip_lower_down_R"]});
    jaw = std::max(jaw, w["jaw_open"]);
  }
  EXPECT_GT(right, 0.3f);
  EXPECT_EQ(left, 0.0f);
  EXPECT_GT(jaw, 0.4f);
}

}  // namespace
}  // namespace touchshell::patient
