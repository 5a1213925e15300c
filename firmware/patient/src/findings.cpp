#include "touchshell/patient/findings.h"

#include <fmt/format.h>

#include <algorithm>
#include <iterator>

#include <nlohmann/json.hpp>

namespace touchshell::patient {

const char* to_string(Mode m) { return m == Mode::normal ? "normal" : "neurological"; }
const char* to_string(Side s) { return s == Side::left ? "left" : "right"; }

namespace {

// The graded items and their top grades (each goes from 0).
struct GradedItem {
  const char* name;
  int Findings::*grade;
  int top;
};
constexpr GradedItem kGradedItems[] = {
    {"facial_palsy", &Findings::facial_palsy, 3}, {"sensory", &Findings::sensory, 2}, {"dysarthria", &Findings::dysarthria, 2}, {"best_gaze", &Findings::best_gaze, 2},
    {"extinction", &Findings::extinction, 2}};

Status in_range(const GradedItem& item, int64_t v) {
  if (v < 0 || v > item.top) return make_error(fmt::format("findings: {} is {}; it goes from 0 to {}", item.name, v, item.top));
  return {};
}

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
  for (const auto& [key, value] : j.items()) {
    const auto graded = std::find_if(std::begin(kGradedItems), std::end(kGradedItems), [&](const GradedItem& item) { return key == item.name; });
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
    } else if (key == "ptosis") {
      if (!value.is_boolean()) return refuse(key, "findings: ptosis must be true or false");
      f.ptosis = value.get<bool>();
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
  return {{"mode", to_string(f.mode)},        {"affected", to_string(f.affected)}, {"facial_palsy", f.facial_palsy},
          {"sensory", f.sensory},             {"dysarthria", f.dysarthria},        {"best_gaze", f.best_gaze},
          {"extinction", f.extinction},       {"ptosis", f.ptosis}};
}

render::MorphWeights resting_weights(const Findings& raw) {
  const Findings f = effective(raw);
  render::MorphWeights w;
  const std::string side = f.affected == Side::left ? "L" : "R";
  constexpr float kDroop[] = {0.0f, 0.3f, 0.7f, 1.0f};
  if (f.facial_palsy > 0) w["droop_" + side] = kDroop[f.facial_palsy];
  if (f.facial_palsy == 3) w["brow_lower_" + side] = 0.35f;
  // The eyes look toward the lesion, which is on the side opposite the weakness.
  constexpr float kGaze[] = {0.0f, 0.5f, 1.0f};
  if (f.best_gaze > 0) w[f.affected == Side::left ? "gaze_right" : "gaze_left"] = kGaze[f.best_gaze];
  if (f.ptosis) w["eyelid_upper_" + side] = 0.35f;
  return w;
}

SideStrength strength(const Findings& raw, Side side) {
  const Findings f = effective(raw);
  if (f.mode == Mode::normal || side != f.affected) return {};
  constexpr double kLower[] = {1.0, 0.75, 0.35, 0.0};
  return {kLower[f.facial_palsy], f.facial_palsy == 3 ? 0.15 : 1.0};  // a central palsy spares the forehead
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

}  // namespace touchshell::patient
