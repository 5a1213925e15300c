// The patient's behaviour: answers to touches by region and mode, repeats held back, the
// drags that move the lips and lids, the blend between modes, the actions under a palsy, and
// its events.
#include "touchshell/patient/patient.h"

#include <gtest/gtest.h>

#include "touchshell/render/head_generator.h"

namespace touchshell::patient {
namespace {

constexpr Nanoseconds kS = 1'000'000'000;

const render::HeadContent& head() {
  static const render::HeadContent h = render::generate_default_head();
  return h;
}

// The skin's rest position at face coordinates (x, y).
Eigen::Vector3f skin_at(double x, double y) {
  const render::ContentPart& skin = head().parts.front();
  const render::FaceLayout& L = render::default_face_layout();
  const Eigen::Vector2f uv(static_cast<float>((x - L.x_min) / (L.x_max - L.x_min)), static_cast<float>((L.y_max - y) / (L.y_max - L.y_min)));
  size_t best = 0;
  for (size_t i = 0; i < skin.uvs.size(); ++i) {
    if ((skin.uvs[i] - uv).squaredNorm() < (skin.uvs[best] - uv).squaredNorm()) best = i;
  }
  return skin.positions[best];
}

struct Recorder {
  EventBus<PatientEvent> bus;
  std::vector<PatientEvent> events;
  Recorder() {
    bus.subscribe([this](const PatientEvent& e) { events.push_back(e); });
  }
  std::vector<PatientEvent> of(PatientEvent::Kind k) const {
    std::vector<PatientEvent> out;
    for (const auto& e : events) {
      if (e.kind == k) out.push_back(e);
    }
    return out;
  }
};

TouchInput down(uint32_t id, Region r, Nanoseconds t, Eigen::Vector3f at = Eigen::Vector3f::Zero()) { return {id, TouchPhase::down, t, at, r}; }

TEST(Patient, NamesEachRegionOnceAndHoldsBackRepeats) {
  Recorder rec;
  Patient p({}, head(), nullptr, nullptr, &rec.bus);
  const PatientLines lines = default_lines();
  Nanoseconds t = kS;
  for (Region r : {Region::forehead, Region::chin, Region::eye_left, Region::eye_right, Region::cheek_left, Region::cheek_right, Region::nose,
                   Region::lip_upper, Region::lip_lower}) {
    p.touch(down(static_cast<uint32_t>(r), r, t));
    t += kS;
  }
  const auto said = rec.of(PatientEvent::Kind::response_started);
  ASSERT_EQ(said.size(), 9u);
  EXPECT_EQ(said[0].text, "That's my forehead.");
  EXPECT_EQ(said[4].text, lines.touched.at(Region::cheek_left));
  // The same region again within repeat_s: no answer; after it: answered.
  p.touch(down(100, Region::lip_lower, t));  // named a second ago
  EXPECT_EQ(rec.of(PatientEvent::Kind::touched).back().reason, "repeat");
  p.touch(down(101, Region::lip_lower, t + 4 * kS));
  EXPECT_EQ(rec.of(PatientEvent::Kind::touched).back().reason, "named");
  // A finger held and moving says nothing more.
  const size_t before = rec.events.size();
  p.touch({101, TouchPhase::move, t + 5 * kS, Eigen::Vector3f(1, 0, 0), Region::lip_lower});
  EXPECT_EQ(rec.events.size(), before);
  p.touch(down(102, Region::none, t + 6 * kS));
  EXPECT_EQ(rec.of(PatientEvent::Kind::touched).back().reason, "no_line");
}

TEST(Patient, SensoryLossOnTheLeftSilencesOrDullsTheLeftOnly) {
  for (int sensory : {1, 2}) {
    Recorder rec;
    Patient p({}, head(), nullptr, nullptr, &rec.bus);
    Findings f;
    f.mode = Mode::neurological;
    f.affected = Side::left;
    f.sensory = sensory;
    ASSERT_TRUE(p.set_findings(f, 0));
    p.touch(down(1, Region::cheek_left, kS));
    p.touch(down(2, Region::cheek_right, 2 * kS));
    const auto touched = rec.of(PatientEvent::Kind::touched);
    ASSERT_EQ(touched.size(), 2u);
    EXPECT_EQ(touched[0].reason, sensory == 1 ? "cannot_feel" : "no_sensation");
    EXPECT_EQ(touched[0].text, sensory == 1 ? "I can't really feel that." : "");
    EXPECT_EQ(touched[1].reason, "named");
    EXPECT_EQ(touched[1].text, "You're touching my right cheek.");
  }
  // In normal mode, the same findings do nothing: both are named.
  Recorder rec;
  Patient p({}, head(), nullptr, nullptr, &rec.bus);
  Findings f;
  f.sensory = 2;
  ASSERT_TRUE(p.set_findings(f, 0));
  p.touch(down(1, Region::cheek_left, kS));
  EXPECT_EQ(rec.of(PatientEvent::Kind::touched).back().reason, "named");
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
  EXPECT_DOUBLE_EQ(l->repeat_s, 1);
  for (const char* bad : {R"({"touched": {"elbow": "x"}})", R"({"cannot_feel": 3})", R"({"volume": 1})", "not json"}) EXPECT_FALSE(lines_from_json(bad)) << bad;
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
}

}  // namespace
}  // namespace touchshell::patient
