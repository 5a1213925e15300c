#include "touchshell/patient/findings.h"

#include <fmt/format.h>

#include <algorithm>
#include <iterator>
#include <optional>

#include <nlohmann/json.hpp>

namespace touchshell::patient {

const char* to_string(Mode m) { return m == Mode::normal ? "normal" : "neurological"; }
const char* to_string(Side s) { return s == Side::left ? "left" : "right"; }
const char* to_string(Palsy p) { return p == Palsy::central ? "central" : "peripheral"; }

namespace {

// The graded items and their top grades (each goes from 0).
struct GradedItem {
  const char* name;
  int Findings::*grade;
  int top;
};
constexpr GradedItem kGradedItems[] = {
    {"consciousness", &Findings::consciousness, 3}, {"questions", &Findings::questions, 2},   {"commands", &Findings::commands, 2},
    {"best_gaze", &Findings::best_gaze, 2},         {"visual_fields", &Findings::visual_fields, 3}, {"facial_palsy", &Findings::facial_palsy, 3},
    {"sensory", &Findings::sensory, 2},             {"language", &Findings::language, 3},     {"dysarthria", &Findings::dysarthria, 2},
    {"extinction", &Findings::extinction, 2}};

// The yes-or-no findings.
struct FlagItem {
  const char* name;
  bool Findings::*flag;
};
constexpr FlagItem kFlagItems[] = {{"ptosis", &Findings::ptosis}, {"tongue_deviation", &Findings::tongue_deviation}};

Status in_range(const GradedItem& item, int64_t v) {
  if (v < 0 || v > item.top) return make_error(fmt::format("findings: {} is {}; it goes from 0 to {}", item.name, v, item.top));
  return {};
}

constexpr const char* kSizes[] = {"small", "normal", "dilated"};
constexpr const char* kReactions[] = {"brisk", "sluggish", "fixed"};

// One pupil from {"size": ..., "reaction": ...}; keys left out keep `p`'s.
Result<Pupil> pupil_from_json(const nlohmann::json& j, Pupil p, const std::string& key) {
  if (!j.is_object()) return make_error(fmt::format("findings: {} must be an object with size and reaction", key));
  for (const auto& [k, v] : j.items()) {
    const bool size = k == "size";
    if (!size && k != "reaction") return make_error(fmt::format("findings: {}.{}: unknown (size or reaction)", key, k));
    const auto& names = size ? kSizes : kReactions;
    const auto at = v.is_string() ? std::find(std::begin(names), std::end(names), v.get<std::string>()) : std::end(names);
    if (at == std::end(names)) {
      return make_error(fmt::format("findings: {}.{} must be one of {}", key, k, fmt::join(std::begin(names), std::end(names), ", ")));
    }
    const auto index = static_cast<int>(at - std::begin(names));
    if (size) {
      p.size = static_cast<PupilSize>(index);
    } else {
      p.reaction = static_cast<PupilReaction>(index);
    }
  }
  return p;
}

nlohmann::json pupil_json(const Pupil& p) { return {{"size", kSizes[static_cast<int>(p.size)]}, {"reaction", kReactions[static_cast<int>(p.reaction)]}}; }

}  // namespace

Status validate_findings(const Findings& f) {
  for (const GradedItem& item : kGradedItems) {
    if (auto s = in_range(item, f.*item.grade); !s) return s;
  }
  return {};
}

Findings effective(const Findings& f) {
  if (f.mode == Mode::neurological) return f;
  Findings none;
  none.affected = f.affected;
  return none;
}

Result<Findings> findings_from_json(const nlohmann::json& j, const Findings& base, std::string* key_at_fault) {
  const auto refuse = [&](const std::string& key, std::string message) -> Error {
    if (key_at_fault != nullptr) *key_at_fault = key;
    return make_error(std::move(message));
  };
  if (!j.is_object()) return refuse("", "findings: expected a JSON object");
  Findings f = base;
  for (const auto& entry : j.items()) {
    // Named, not a structured binding: clang 14 (the fuzzer's build) cannot capture one.
    const std::string& key = entry.key();
    const nlohmann::json& value = entry.value();
    const auto graded = std::find_if(std::begin(kGradedItems), std::end(kGradedItems), [&](const GradedItem& item) { return key == item.name; });
    const auto flag = std::find_if(std::begin(kFlagItems), std::end(kFlagItems), [&](const FlagItem& item) { return key == item.name; });
    if (key == "mode" || key == "affected") {
      if (!value.is_string()) return refuse(key, fmt::format("findings: {} must be a string", key));
      const std::string v = value.get<std::string>();
      if (key == "mode") {
        if (v != "normal" && v != "neurological") return refuse(key, fmt::format("findings: mode is \"{}\"; expected normal or neurological", v));
        f.mode = v == "normal" ? Mode::normal : Mode::neurological;
      } else {
        if (v != "left" && v != "right") return refuse(key, fmt::format("findings: affected is \"{}\"; expected left or right", v));
        f.affected = v == "left" ? Side::left : Side::right;
      }
    } else if (key == "palsy") {
      if (!value.is_string() || (value != "central" && value != "peripheral")) return refuse(key, "findings: palsy must be \"central\" or \"peripheral\"");
      f.palsy = value == "central" ? Palsy::central : Palsy::peripheral;
    } else if (key == "gaze_to") {
      if (!value.is_string() || (value != "lesion" && value != "left" && value != "right")) {
        return refuse(key, "findings: gaze_to must be \"lesion\" (away from the weak side), \"left\" or \"right\"");
      }
      f.gaze_to = value == "lesion" ? std::nullopt : std::optional<Side>(value == "left" ? Side::left : Side::right);
    } else if (key == "pupil_left" || key == "pupil_right") {
      Pupil& p = key == "pupil_left" ? f.pupil_left : f.pupil_right;
      auto read = pupil_from_json(value, p, key);
      if (!read) return refuse(key, read.error().message);
      p = *read;
    } else if (flag != std::end(kFlagItems)) {
      if (!value.is_boolean()) return refuse(key, fmt::format("findings: {} must be true or false", key));
      f.*flag->flag = value.get<bool>();
    } else if (graded != std::end(kGradedItems)) {
      if (!value.is_number_integer()) return refuse(key, fmt::format("findings: {} must be a whole number", key));
      const int64_t v = value.get<int64_t>();
      if (auto s = in_range(*graded, v); !s) return refuse(key, s.error().message);
      f.*graded->grade = static_cast<int>(v);
    } else {
      return refuse(key, fmt::format("findings: unknown key \"{}\"", key));
    }
  }
  // Every key given is in range, so only `base` can be out of it: the request as a whole.
  if (auto s = validate_findings(f); !s) return refuse("", s.error().message);
  return f;
}

nlohmann::json to_json(const Findings& f) {
  nlohmann::json j = {{"mode", to_string(f.mode)}, {"affected", to_string(f.affected)}, {"palsy", to_string(f.palsy)},
                      {"gaze_to", f.gaze_to ? to_string(*f.gaze_to) : "lesion"}};
  for (const GradedItem& item : kGradedItems) j[item.name] = f.*item.grade;
  for (const FlagItem& item : kFlagItems) j[item.name] = f.*item.flag;
  j["pupil_left"] = pupil_json(f.pupil_left);
  j["pupil_right"] = pupil_json(f.pupil_right);
  return j;
}

render::MorphWeights resting_weights(const Findings& raw) {
  const Findings f = effective(raw);
  render::MorphWeights w;
  const std::string side = f.affected == Side::left ? "L" : "R";
  constexpr float kDroop[] = {0.0f, 0.3f, 0.7f, 1.0f};
  if (f.facial_palsy > 0) w["droop_" + side] = kDroop[f.facial_palsy];
  const bool peripheral = f.palsy == Palsy::peripheral;
  if (f.facial_palsy == 3 || (peripheral && f.facial_palsy >= 2)) w["brow_lower_" + side] = 0.35f;
  if (peripheral && f.facial_palsy >= 2) w["eye_wide_" + side] = 0.3f;  // the lid's closing muscle is weak: the eye stands open
  // The eyes look toward the lesion, which is on the side opposite the weakness, unless the
  // instructor turns them.
  constexpr float kGaze[] = {0.0f, 0.5f, 1.0f};
  const Side lesion = f.affected == Side::left ? Side::right : Side::left;
  if (f.best_gaze > 0) w[f.gaze_to.value_or(lesion) == Side::left ? "gaze_left" : "gaze_right"] = kGaze[f.best_gaze];
  // Drowsy, the lids hang; obtunded or unresponsive, the eyes are closed.
  constexpr float kLids[] = {0.0f, 0.4f, 0.85f, 1.0f};
  for (const char* s : {"L", "R"}) w[std::string("eyelid_upper_") + s] = kLids[f.consciousness];
  if (f.ptosis) w["eyelid_upper_" + side] = std::max(w["eyelid_upper_" + side], 0.35f);
  for (const auto& [p, s] : {std::pair{f.pupil_left, "_L"}, std::pair{f.pupil_right, "_R"}}) {
    if (p.size == PupilSize::dilated) w[std::string("pupil_dilate") + s] = 1.0f;
    if (p.size == PupilSize::small) w[std::string("pupil_constrict") + s] = 0.6f;
  }
  std::erase_if(w, [](const auto& kv) { return kv.second == 0.0f; });
  return w;
}

SideStrength strength(const Findings& raw, Side side) {
  const Findings f = effective(raw);
  if (f.mode == Mode::normal || side != f.affected) return {};
  constexpr double kLower[] = {1.0, 0.75, 0.35, 0.0};
  const double lower = kLower[f.facial_palsy];
  if (f.palsy == Palsy::peripheral) return {lower, lower};  // the whole side, forehead too
  return {lower, f.facial_palsy == 3 ? 0.15 : 1.0};  // a central palsy spares the forehead
}

render::MorphWeights mouth_by_strength(const render::MorphWeights& mouth, const Findings& f) {
  const double left = strength(f, Side::left).lower, right = strength(f, Side::right).lower;
  render::MorphWeights out;
  for (const auto& [name, value] : mouth) {
    const bool l = name.ends_with("_L"), r = name.ends_with("_R");
    out[name] = static_cast<float>(value * (l ? left : r ? right : 1.0));
  }
  return out;
}

Consistency check_consistency(const Findings& raw) {
  const Findings f = effective(raw);
  Consistency c;
  const char* weak = to_string(f.affected);
  const bool left_weak = f.affected == Side::left;
  const char* hemisphere = left_weak ? "right hemisphere" : "left hemisphere";
  const bool lateral = f.facial_palsy > 0 || f.sensory > 0 || f.extinction > 0 || f.visual_fields == 1 || f.visual_fields == 2 || f.best_gaze > 0 ||
                       f.ptosis || f.tongue_deviation;
  const bool peripheral = f.palsy == Palsy::peripheral && f.facial_palsy > 0;
  if (peripheral) {
    c.lesion = fmt::format("the {} facial nerve (peripheral)", weak);
  } else if (lateral || f.language > 0) {
    c.lesion = lateral ? hemisphere : "left hemisphere";  // language alone: the dominant side, in most people
  }
  const auto warn = [&](std::string w) { c.warnings.push_back(std::move(w)); };
  if (peripheral && (f.sensory > 0 || f.extinction > 0 || f.visual_fields > 0 || f.best_gaze > 0 || f.language > 0 || f.dysarthria > 0 || f.tongue_deviation ||
                     f.consciousness > 0)) {
    warn("a peripheral (Bell's) palsy is the facial nerve alone: the other deficits point to a stroke, whose facial palsy spares the forehead");
  }
  const Side lesion = left_weak ? Side::right : Side::left;
  if (f.best_gaze > 0 && f.gaze_to && *f.gaze_to != lesion) {
    warn(fmt::format("the eyes turn toward the weak ({}) side: a hemispheric stroke turns them toward the lesion; toward the weak side fits a brainstem lesion or a seizure", weak));
  }
  if (f.language > 0 && lateral && left_weak) {
    warn("aphasia with a left-sided deficit: language sits in the left hemisphere in most people, so a right-hemisphere lesion rarely causes it");
  }
  if (f.extinction > 0 && !left_weak && f.language == 0) {
    warn("neglect with a right-sided deficit and no aphasia: neglect comes mostly from the right hemisphere, and a left-hemisphere lesion large enough to cause it usually brings aphasia");
  }
  if (f.visual_fields == 3) warn("bilateral blindness needs both occipital lobes (the top of the basilar artery): not one hemispheric lesion");
  if (f.consciousness == 3 && (f.questions < 2 || f.commands < 2)) warn("an unresponsive patient (1a = 3) scores 2 on the questions and the commands (1b, 1c)");
  if (f.language == 3 && f.questions < 2) warn("a mute or globally aphasic patient (9 = 3) cannot answer the questions: 1b scores 2");
  if (f.tongue_deviation && f.palsy == Palsy::peripheral) warn("the tongue is the hypoglossal nerve: a Bell's palsy leaves it straight");
  for (const auto& [p, eye] : {std::pair{f.pupil_left, "left"}, std::pair{f.pupil_right, "right"}}) {
    if (p.size == PupilSize::dilated && p.reaction == PupilReaction::fixed) {
      warn(fmt::format("a fixed, dilated {} pupil is a third nerve palsy (herniation, an aneurysm): an emergency beyond one hemispheric stroke", eye));
    }
  }
  return c;
}

nlohmann::json to_json(const Consistency& c) { return {{"lesion", c.lesion}, {"warnings", c.warnings}}; }

}  // namespace touchshell::patient
