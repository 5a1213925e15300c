#include "touchshell/patient/exam.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <map>
#include <numeric>
#include <random>
#include <sstream>

namespace touchshell::patient {

const std::vector<ExamCommandInfo>& exam_commands() {
  static const std::vector<ExamCommandInfo> all = {
      {ExamCommand::close_eyes_tightly, "close_eyes_tightly", "Close your eyes tightly.", 2.5},
      {ExamCommand::show_teeth, "show_teeth", "Show me your teeth.", 2.0},
      {ExamCommand::puff_cheeks, "puff_cheeks", "Puff out your cheeks.", 2.0},
      {ExamCommand::raise_eyebrows, "raise_eyebrows", "Raise your eyebrows.", 2.0},
      {ExamCommand::stick_out_tongue, "stick_out_tongue", "Stick out your tongue.", 2.5},
      {ExamCommand::fingers_left, "fingers_left", "Can you see my fingers? (on the patient's left)", 0},
      {ExamCommand::fingers_right, "fingers_right", "Can you see my fingers? (on the patient's right)", 0},
      {ExamCommand::pen_light_left, "pen_light_left", "A pen light in the left eye.", 2.0},
      {ExamCommand::pen_light_right, "pen_light_right", "A pen light in the right eye.", 2.0},
  };
  return all;
}

const ExamCommandInfo& info(ExamCommand c) {
  for (const ExamCommandInfo& i : exam_commands()) {
    if (i.command == c) return i;
  }
  return exam_commands().front();
}

std::optional<ExamCommand> exam_command_from_id(const std::string& id) {
  for (const ExamCommandInfo& i : exam_commands()) {
    if (id == i.id) return i.command;
  }
  return std::nullopt;
}

std::string refusal(ExamCommand c, const Findings& raw) {
  if (c == ExamCommand::pen_light_left || c == ExamCommand::pen_light_right) return "";  // a reflex
  const Findings f = effective(raw);
  if (f.consciousness >= 3) return "unresponsive";
  if (f.consciousness == 2) return "unroused";
  const bool fingers = c == ExamCommand::fingers_left || c == ExamCommand::fingers_right;
  if (f.language == 3) return fingers ? "mute" : "not_understood";
  if (fingers) return "";
  if (f.commands >= 2 || (f.commands == 1 && c != ExamCommand::close_eyes_tightly)) return "not_understood";
  return "";
}

render::MorphWeights command_weights(ExamCommand c, const Findings& raw) {
  const Findings f = effective(raw);
  const SideStrength l = strength(f, Side::left), r = strength(f, Side::right);
  render::MorphWeights w;
  const auto sides = [&](const std::string& shape, double k, double left, double right) {
    w[shape + "_L"] = static_cast<float>(k * left);
    w[shape + "_R"] = static_cast<float>(k * right);
  };
  switch (c) {
    case ExamCommand::close_eyes_tightly:
      // A lid closes as far as its muscle lets it; where it cannot, the eyeball is seen
      // rolling up behind it (Bell's phenomenon), which is why the gaze turns up.
      sides("eyelid_upper", 1, 0.5 + 0.5 * l.upper, 0.5 + 0.5 * r.upper);
      sides("eyelid_lower", 0.6, l.upper, r.upper);
      sides("brow_lower", 0.5, l.upper, r.upper);
      w["nose_wrinkle"] = 0.3f;
      if (std::min(l.upper, r.upper) < 0.9) w["gaze_up"] = 0.8f;
      break;
    case ExamCommand::show_teeth:
      sides("smile", 1, l.lower, r.lower);
      sides("lip_upper_up", 0.9, l.lower, r.lower);
      sides("lip_lower_down", 0.7, l.lower, r.lower);
      sides("lips_wide", 0.6, l.lower, r.lower);
      w["jaw_open"] = 0.1f;
      break;
    case ExamCommand::puff_cheeks:
      // A weak side cannot hold the air: its cheek fills less and its corner leaks open.
      sides("cheek_puff", 1, l.lower, r.lower);
      sides("lips_pucker", 0.5, l.lower, r.lower);
      sides("lip_lower_down", 0.5, 1 - l.lower, 1 - r.lower);
      break;
    case ExamCommand::raise_eyebrows:
      sides("brow_raise", 1, l.upper, r.upper);
      sides("eye_wide", 0.5, l.upper, r.upper);
      break;
    case ExamCommand::stick_out_tongue:
      w["tongue_out"] = 1.0f;
      w["jaw_open"] = 0.4f;
      if (f.mode == Mode::neurological && f.tongue_deviation) w[f.affected == Side::left ? "tongue_left" : "tongue_right"] = 1.0f;
      break;
    case ExamCommand::pen_light_left:
    case ExamCommand::pen_light_right: {
      // Light in either eye reaches both pupils; each constricts as far as it can.
      constexpr float kConstrict[] = {0.9f, 0.35f, 0.0f};  // brisk, sluggish, fixed
      w["pupil_constrict_L"] = kConstrict[static_cast<int>(f.pupil_left.reaction)];
      w["pupil_constrict_R"] = kConstrict[static_cast<int>(f.pupil_right.reaction)];
      w["eyelid_lower_L"] = w["eyelid_lower_R"] = 0.2f;  // a squint against the light
      break;
    }
    case ExamCommand::fingers_left:
    case ExamCommand::fingers_right:
      break;
  }
  std::erase_if(w, [](const auto& kv) { return kv.second == 0.0f; });
  return w;
}

std::string fingers_answer(Side field, const Findings& raw) {
  const Findings f = effective(raw);
  if (f.visual_fields == 3) return "fingers_unseen";
  if (field != f.affected || f.visual_fields == 0) return "fingers_seen";
  return f.visual_fields == 1 ? "fingers_unsure" : "fingers_unseen";
}

namespace {

// Near words a patient puts in place of the intended one (semantic and formal
// paraphasias), for the words the patient's lines use most.
const std::map<std::string, std::string>& near_words() {
  static const std::map<std::string, std::string> m = {
      {"cheek", "chin"},     {"chin", "cheek"},    {"forehead", "foreleg"}, {"nose", "mouth"},        {"mouth", "nose"},   {"lip", "lid"},
      {"eye", "ear"},        {"ear", "eye"},       {"left", "right"},       {"right", "left"},        {"touching", "tapping"}, {"head", "bed"},
      {"nurse", "purse"},    {"today", "tomorrow"}, {"hello", "yellow"},   {"december", "november"}, {"sixty", "seventy"}, {"name", "game"},
      {"feel", "fill"},      {"dull", "doll"},     {"careful", "cheerful"}, {"upper", "supper"},      {"lower", "flower"}, {"hurts", "hums"},
      {"understand", "underhand"}, {"sorry", "story"}, {"where", "wear"}, {"think", "thing"},       {"really", "rarely"},
  };
  return m;
}

// A sound slip: one consonant swapped for its neighbour in place or voicing.
std::string sound_slip(const std::string& word, std::mt19937_64& rng) {
  static const std::map<char, char> swap = {{'b', 'p'}, {'p', 'b'}, {'d', 't'}, {'t', 'd'}, {'g', 'k'}, {'k', 'g'}, {'c', 't'}, {'m', 'n'},
                                            {'n', 'm'}, {'f', 'v'}, {'v', 'f'}, {'l', 'r'}, {'r', 'l'}, {'s', 'z'}, {'z', 's'}, {'h', 'f'},
                                            {'w', 'v'}, {'y', 'j'}, {'j', 'y'}, {'x', 'k'}, {'q', 'k'}};
  std::vector<size_t> at;
  for (size_t i = 0; i < word.size(); ++i) {
    if (swap.contains(static_cast<char>(std::tolower(static_cast<unsigned char>(word[i]))))) at.push_back(i);
  }
  if (at.empty()) return "n" + word;  // a vowel-only word ("I", "a") gains a sound
  std::string out = word;
  const size_t i = at[std::uniform_int_distribution<size_t>(0, at.size() - 1)(rng)];
  const char lower = swap.at(static_cast<char>(std::tolower(static_cast<unsigned char>(word[i]))));
  out[i] = std::isupper(static_cast<unsigned char>(word[i])) != 0 ? static_cast<char>(std::toupper(static_cast<unsigned char>(lower))) : lower;
  return out;
}

uint64_t fnv1a(const std::string& s) {
  uint64_t h = 1469598103934665603ull;
  for (unsigned char c : s) h = (h ^ c) * 1099511628211ull;
  return h;
}

}  // namespace

std::string aphasic(const std::string& line, int language, uint64_t seed) {
  if (language <= 0) return line;
  if (language >= 3) return "";
  // Words with the punctuation around them kept apart: "cheek." is "cheek" and ".".
  struct Token {
    std::string before, word, after;
  };
  std::vector<Token> tokens;
  std::istringstream in(line);
  for (std::string raw; in >> raw;) {
    const size_t a = raw.find_first_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ");
    if (a == std::string::npos) {
      tokens.push_back({raw, "", ""});
      continue;
    }
    const size_t b = raw.find_last_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ");
    tokens.push_back({raw.substr(0, a), raw.substr(a, b - a + 1), raw.substr(b + 1)});
  }
  std::vector<size_t> words;
  for (size_t i = 0; i < tokens.size(); ++i) {
    if (!tokens[i].word.empty()) words.push_back(i);
  }
  // How many words change: a fixed share, so that a grade always reads as that grade.
  const size_t n = words.size();
  const size_t changed = language == 1 ? std::max<size_t>(1, (n + 3) / 6) : (4 * n + 9) / 10;
  std::mt19937_64 rng(seed ^ fnv1a(line));
  std::shuffle(words.begin(), words.end(), rng);
  words.resize(std::min(changed, n));
  const double pause = language == 1 ? 0.3 : 0.5;
  std::vector<bool> pause_before(tokens.size(), false);
  for (size_t i : words) {
    Token& t = tokens[i];
    std::string lower = t.word;
    std::transform(lower.begin(), lower.end(), lower.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    const auto near = near_words().find(lower);
    std::string to = near != near_words().end() ? near->second : sound_slip(t.word, rng);
    if (near != near_words().end() && std::isupper(static_cast<unsigned char>(t.word[0])) != 0) to[0] = static_cast<char>(std::toupper(static_cast<unsigned char>(to[0])));
    t.word = to;
    pause_before[i] = std::bernoulli_distribution(pause)(rng);
  }
  std::string out;
  for (size_t i = 0; i < tokens.size(); ++i) {
    if (!out.empty()) out += ' ';
    if (pause_before[i]) out += "um... ";  // a word-finding pause
    out += tokens[i].before + tokens[i].word + tokens[i].after;
  }
  return out;
}

}  // namespace touchshell::patient
