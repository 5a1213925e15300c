#pragma once
// The patient's voice: espeak-ng synthesises a line to 16-bit PCM with the phonemes' timing,
// in a style that dysarthria changes (slower, lower, flatter, with blurred consonants). The
// phoneme timeline drives the mouth's visemes for lip-sync. Audio goes to a sink: a WAV
// writer in headless runs and tests (ALSA on the box comes with the appliance's backends).

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "touchshell/core/result.h"
#include "touchshell/core/time.h"
#include "touchshell/render/head_content.h"

namespace touchshell::patient {

struct SpeechStyle {
  int rate_wpm = 165;  // espeak-ng's words per minute
  int pitch = 48;      // 0-100
  int range = 55;      // pitch range, 0 monotone - 100
  int word_gap_10ms = 0;
  double articulation_hz = 0;  // > 0: a low-pass at this corner blurs the consonants
};

// The style for NIHSS dysarthria 0 (normal), 1 (mild to moderate: slower, flatter) or 2
// (severe: much slower, lower, nearly monotone, slurred). Pure.
SpeechStyle speech_style(int dysarthria);

struct PhonemeMark {
  double seconds = 0;   // from the start of the audio
  std::string phoneme;  // espeak-ng's mnemonic, e.g. "aI", "m", "_:" (a pause)
};

struct Utterance {
  std::string text;
  int sample_rate = 22050;
  std::vector<int16_t> pcm;  // mono
  std::vector<PhonemeMark> phonemes;
  double seconds() const { return sample_rate > 0 ? static_cast<double>(pcm.size()) / sample_rate : 0; }
};

// espeak-ng, initialised once per process, used under a lock (it keeps global state).
class Speech {
 public:
  static Result<std::unique_ptr<Speech>> create(const std::string& voice = "en");
  Result<Utterance> synthesize(const std::string& text, const SpeechStyle& style);

 private:
  Speech() = default;
};

// The mouth's shape for a phoneme: jaw_open, each side's lips_wide_L/R, lips_pucker_L/R and
// lip halves, and closed lips for m, b, p. Pure.
render::MorphWeights viseme(const std::string& phoneme);

// The mouth at `seconds` into an utterance: each phoneme's viseme, cross-faded over 60 ms
// into the next so that the mouth moves smoothly; nothing before the start or after the end.
render::MorphWeights mouth_at(const Utterance& utterance, double seconds);

// The RMS of the samples in [from, to) seconds, 0-1 of full scale.
double rms(const Utterance& utterance, double from_s, double to_s);

// Where the patient's voice goes.
class AudioSink {
 public:
  virtual ~AudioSink() = default;
  virtual Status play(const Utterance& utterance, const std::string& name) = 0;
};

// Writes each utterance as <folder>/<count>_<name>.wav (16-bit mono PCM), atomically.
class WavSink : public AudioSink {
 public:
  explicit WavSink(std::filesystem::path folder) : folder_(std::move(folder)) {}
  Status play(const Utterance& utterance, const std::string& name) override;
  const std::filesystem::path& last_file() const { return last_; }

 private:
  std::filesystem::path folder_, last_;
  int count_ = 0;
};

// A WAV file's bytes. Pure.
std::string wav_bytes(const Utterance& utterance);

}  // namespace touchshell::patient
