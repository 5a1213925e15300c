#include "touchshell/patient/speech.h"

#include <espeak-ng/speak_lib.h>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <mutex>

#include "touchshell/core/atomic_file.h"

namespace touchshell::patient {

SpeechStyle speech_style(int dysarthria) {
  if (dysarthria <= 0) return {};
  if (dysarthria == 1) return {125, 42, 30, 2, 3200};
  return {92, 36, 12, 6, 1600};
}

namespace {

std::mutex& espeak_mutex() {
  static std::mutex m;
  return m;
}
int g_sample_rate = 22050;  // espeak_Initialize's answer

// What the synthesis callback collects.
struct Collect {
  std::vector<int16_t>* pcm;
  std::vector<PhonemeMark>* phonemes;
};

int on_synth(short* wav, int samples, espeak_EVENT* events) {
  if (events == nullptr) return 0;
  auto* c = static_cast<Collect*>(events->user_data);
  if (c == nullptr) return 0;
  if (wav != nullptr && samples > 0) c->pcm->insert(c->pcm->end(), wav, wav + samples);
  for (espeak_EVENT* e = events; e->type != espeakEVENT_LIST_TERMINATED; ++e) {
    if (e->type != espeakEVENT_PHONEME) continue;
    char name[9] = {};
    std::memcpy(name, e->id.string, 8);
    c->phonemes->push_back({e->audio_position / 1000.0, name});
  }
  return 0;  // 0: go on
}

// A one-pole low-pass, run forward: consonants' bursts and hiss lose their edge.
void low_pass(std::vector<int16_t>& pcm, int rate, double corner_hz) {
  const double a = std::exp(-2 * 3.141592653589793 * corner_hz / rate);
  double y = 0;
  for (int16_t& s : pcm) {
    y = (1 - a) * s + a * y;
    s = static_cast<int16_t>(std::clamp(std::lround(y), -32768L, 32767L));
  }
}

}  // namespace

Result<std::unique_ptr<Speech>> Speech::create(const std::string& voice) {
  std::lock_guard lock(espeak_mutex());
  static int rate = 0;
  static std::string error;
  static bool tried = false;
  if (!tried) {
    tried = true;
    rate = espeak_Initialize(AUDIO_OUTPUT_SYNCHRONOUS, 200, nullptr, espeakINITIALIZE_PHONEME_EVENTS | espeakINITIALIZE_DONT_EXIT);
    if (rate <= 0) error = "speech: espeak_Initialize failed (is espeak-ng-data installed?)";
    if (rate > 0) g_sample_rate = rate;
    espeak_SetSynthCallback(on_synth);
  }
  if (!error.empty()) return make_error(error);
  if (espeak_SetVoiceByName(voice.c_str()) != EE_OK) return make_error(fmt::format("speech: espeak-ng has no voice \"{}\"", voice));
  return std::unique_ptr<Speech>(new Speech);
}

Result<Utterance> Speech::synthesize(const std::string& text, const SpeechStyle& style) {
  if (text.empty()) return make_error("speech: nothing to say");
  std::lock_guard lock(espeak_mutex());
  Utterance u;
  u.text = text;
  u.sample_rate = g_sample_rate;
  Collect collect{&u.pcm, &u.phonemes};
  espeak_SetParameter(espeakRATE, std::clamp(style.rate_wpm, espeakRATE_MINIMUM, espeakRATE_MAXIMUM), 0);
  espeak_SetParameter(espeakPITCH, std::clamp(style.pitch, 0, 100), 0);
  espeak_SetParameter(espeakRANGE, std::clamp(style.range, 0, 100), 0);
  espeak_SetParameter(espeakWORDGAP, std::max(0, style.word_gap_10ms), 0);
  const espeak_ERROR e = espeak_Synth(text.c_str(), text.size() + 1, 0, POS_CHARACTER, 0, espeakCHARS_UTF8, nullptr, &collect);
  if (e != EE_OK) return make_error(fmt::format("speech: espeak_Synth failed ({}) on \"{}\"", static_cast<int>(e), text));
  espeak_Synchronize();
  if (u.pcm.empty()) return make_error(fmt::format("speech: espeak-ng made no audio for \"{}\"", text));
  if (style.articulation_hz > 0) low_pass(u.pcm, u.sample_rate, style.articulation_hz);
  return u;
}

render::MorphWeights viseme(const std::string& p) {
  if (p.empty() || p[0] == '_') return {};  // a pause: the mouth rests
  const char c = p[0];
  if (c == 'm' || c == 'b' || c == 'p') return {{"jaw_open", 0.0f}};  // lips together
  // The lips' shapes per side, so that a palsy can weaken one (mouth_by_strength).
  if (c == 'f' || c == 'v') return {{"jaw_open", 0.1f}, {"lip_upper_up_L", 0.2f}, {"lip_upper_up_R", 0.2f}};
  if (c == 'u' || c == 'U' || c == 'o' || c == 'O' || c == 'w') return {{"jaw_open", 0.3f}, {"lips_pucker_L", 0.6f}, {"lips_pucker_R", 0.6f}};
  if (c == 'i' || c == 'I' || c == 'e' || c == 'E') return {{"jaw_open", 0.25f}, {"lips_wide_L", 0.5f}, {"lips_wide_R", 0.5f}};
  if (c == 'a' || c == 'A' || c == 'V' || c == '0' || c == '@' || c == '3') {
    return {{"jaw_open", 0.6f}, {"lip_lower_down_L", 0.2f}, {"lip_lower_down_R", 0.2f}};
  }
  return {{"jaw_open", 0.2f}};  // other consonants: a little open
}

render::MorphWeights mouth_at(const Utterance& u, double t) {
  if (u.phonemes.empty() || t < 0 || t > u.seconds()) return {};
  size_t k = 0;
  while (k + 1 < u.phonemes.size() && u.phonemes[k + 1].seconds <= t) ++k;
  if (t < u.phonemes[k].seconds) return {};
  render::MorphWeights w = viseme(u.phonemes[k].phoneme);
  constexpr double kFade = 0.06;
  if (k + 1 < u.phonemes.size() && u.phonemes[k + 1].seconds - t < kFade) {
    const double a = 1 - (u.phonemes[k + 1].seconds - t) / kFade;  // 0 -> 1 toward the next
    render::MorphWeights next = viseme(u.phonemes[k + 1].phoneme);
    for (auto& [name, value] : w) value = static_cast<float>((1 - a) * value);
    for (const auto& [name, value] : next) w[name] += static_cast<float>(a * value);
  }
  return w;
}

double rms(const Utterance& u, double from, double to) {
  const auto a = static_cast<size_t>(std::clamp(from, 0.0, u.seconds()) * u.sample_rate);
  const auto b = static_cast<size_t>(std::clamp(to, 0.0, u.seconds()) * u.sample_rate);
  if (b <= a) return 0;
  double s = 0;
  for (size_t i = a; i < b && i < u.pcm.size(); ++i) s += static_cast<double>(u.pcm[i]) * u.pcm[i];
  return std::sqrt(s / static_cast<double>(b - a)) / 32768.0;
}

std::string wav_bytes(const Utterance& u) {
  std::string out;
  const auto put32 = [&](uint32_t v) { for (int i = 0; i < 4; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xff)); };
  const auto put16 = [&](uint16_t v) { for (int i = 0; i < 2; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xff)); };
  const auto data = static_cast<uint32_t>(u.pcm.size() * 2);
  out += "RIFF";
  put32(36 + data);
  out += "WAVEfmt ";
  put32(16);
  put16(1);  // PCM
  put16(1);  // mono
  put32(static_cast<uint32_t>(u.sample_rate));
  put32(static_cast<uint32_t>(u.sample_rate) * 2);
  put16(2);
  put16(16);
  out += "data";
  put32(data);
  for (int16_t s : u.pcm) put16(static_cast<uint16_t>(s));
  return out;
}

Status WavSink::play(const Utterance& u, const std::string& name) {
  std::error_code ec;
  std::filesystem::create_directories(folder_, ec);
  if (ec) return make_error(fmt::format("audio: {}: cannot create the folder: {}", folder_.string(), ec.message()));
  std::string safe;
  for (char c : name) safe.push_back(std::isalnum(static_cast<unsigned char>(c)) != 0 ? c : '_');
  const std::filesystem::path file = folder_ / fmt::format("{:04d}_{}.wav", ++count_, safe.substr(0, 40));
  if (auto s = write_file_atomically(file, wav_bytes(u)); !s) return s;
  last_ = file;
  return {};
}

}  // namespace touchshell::patient
