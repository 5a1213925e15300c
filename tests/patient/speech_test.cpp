// The patient's voice with espeak-ng: audible audio, dysarthria slower and longer, the
// mouth in step with the phonemes, the WAV sink.
#include "touchshell/patient/speech.h"

#include <gtest/gtest.h>

#include "test_support.h"

namespace touchshell::patient {
namespace {

Speech& speech() {
  static std::unique_ptr<Speech> s = [] {
    auto made = Speech::create();
    if (!made) throw std::runtime_error(made.error().message);
    return std::move(*made);
  }();
  return *s;
}

TEST(Speech, DysarthriaIsSlowerAndBothAreAudible) {
  const std::string line = "You're touching my left cheek.";
  auto normal = speech().synthesize(line, speech_style(0));
  ASSERT_TRUE(normal) << normal.error().message;
  auto slurred = speech().synthesize(line, speech_style(2));
  ASSERT_TRUE(slurred) << slurred.error().message;
  EXPECT_GT(normal->seconds(), 0.8);
  EXPECT_GT(slurred->seconds(), 1.3 * normal->seconds());
  EXPECT_GT(rms(*normal, 0, normal->seconds()), 0.02);
  EXPECT_GT(rms(*slurred, 0, slurred->seconds()), 0.02);
  // Dysarthria 1 lies between.
  auto mild = speech().synthesize(line, speech_style(1));
  ASSERT_TRUE(mild);
  EXPECT_GT(mild->seconds(), normal->seconds());
  EXPECT_LT(mild->seconds(), slurred->seconds());
}

TEST(Speech, TheMouthMovesInStepWithThePhonemes) {
  auto u = speech().synthesize("Hello. Are you my nurse today?", speech_style(0));
  ASSERT_TRUE(u);
  ASSERT_GT(u->phonemes.size(), 10u);
  for (size_t k = 1; k < u->phonemes.size(); ++k) EXPECT_GE(u->phonemes[k].seconds, u->phonemes[k - 1].seconds);
  // Just after each phoneme starts, the mouth has that phoneme's shape.
  int checked = 0;
  for (size_t k = 0; k + 1 < u->phonemes.size(); ++k) {
    const double t = u->phonemes[k].seconds + 0.005;
    if (u->phonemes[k + 1].seconds - t < 0.07) continue;  // a short one is already fading into the next
    const auto expected = viseme(u->phonemes[k].phoneme);
    const auto got = mouth_at(*u, t);
    const float e = expected.count("jaw_open") ? expected.at("jaw_open") : 0.0f, g = got.count("jaw_open") ? got.at("jaw_open") : 0.0f;
    EXPECT_NEAR(g, e, 1e-4f) << u->phonemes[k].phoneme << " at " << t;
    ++checked;
  }
  EXPECT_GT(checked, 5);
  // The jaw is open where the sound is loud and at rest after the end.
  double open_energy = 0, closed_energy = 0;
  int open = 0, closed = 0;
  for (double t = 0; t + 0.02 < u->seconds(); t += 0.02) {
    const auto m = mouth_at(*u, t + 0.01);
    const float jaw = m.count("jaw_open") ? m.at("jaw_open") : 0.0f;
    const double e = rms(*u, t, t + 0.02);
    if (jaw >= 0.25f) open_energy += e, ++open;
    if (jaw < 0.05f) closed_energy += e, ++closed;
  }
  ASSERT_GT(open, 3);
  ASSERT_GT(closed, 3);
  EXPECT_GT(open_energy / open, 1.5 * closed_energy / closed);
  EXPECT_TRUE(mouth_at(*u, u->seconds() + 0.1).empty());
}

TEST(Speech, NothingToSayIsAnError) { EXPECT_FALSE(speech().synthesize("", speech_style(0))); }

TEST(WavSink, WritesPlayableFiles) {
  testing::TempDir dir;
  WavSink sink(dir.path() / "audio");
  auto u = speech().synthesize("Ouch.", speech_style(0));
  ASSERT_TRUE(u);
  ASSERT_TRUE(sink.play(*u, "pain line"));
  const std::string bytes = testing::read_file(sink.last_file());
  EXPECT_EQ(bytes.substr(0, 4), "RIFF");
  EXPECT_EQ(bytes.substr(8, 8), "WAVEfmt ");
  EXPECT_EQ(bytes.size(), 44 + 2 * u->pcm.size());
  EXPECT_NE(sink.last_file().filename().string().find("pain_line"), std::string::npos);
}

}  // namespace
}  // namespace touchshell::patient
