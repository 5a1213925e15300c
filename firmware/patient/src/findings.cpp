#include "touchshell/patient/findings.h"

#include <fmt/format.h>

#include <nlohmann/json.hpp>

namespace touchshell::patient {

const char* to_string(Mode m) { return m == Mode::normal ? "normal" : "neurological"; }
const char* to_string(Side s) { return s == Side::left ? "left" : "right"; }

Status validate_findings(const Findings& f) {
  const auto in = [](const char* name, int v, int hi) -> Status {
    if (v < 0 || v > hi) return make_error(fmt::format("findings: {} is {}; it goes from 0 to {}", name, v, hi));
    return {};
  };
  for (const Status& s : {in("facial_palsy", f.facial_palsy, 3), in("sensory", f.sensory, 2), in("dysarthria", f.dysarthria, 2),
                          in("best_gaze", f.best_gaze, 2)}) {
    if (!s) return s;
  }
  return {};
}

Findings effective(const Findings& f) {
  if (f.mode == Mode::neurological) return f;
  Findings none;
  none.affected = f.affected;
  return none;
}

Result<Findings> findings_from_json(const nlohmann::json& j, const Findings& base) {
  if (!j.is_object()) return make_error("findings: expected a JSON object");
  Findings f = base;
  for (const auto& [key, value] : j.items()) {
    if (key == "mode" || key == "affected") {
      if (!value.is_string()) return make_error(fmt::format("findings: {} must be a string", key));
      const std::string v = value.get<std::string>();
      if (key == "mode") {
        if (v != "normal" && v != "neurological") return make_error(fmt::format("findings: mode is \"{}\"; expected normal or neurological", v));
        f.mode = v == "normal" ? Mode::normal : Mode::neurological;
      } else {
        if (v != "left" && v != "right") return make_error(fmt::format("findings: affected is \"{}\"; expected left or right", v));
        f.affected = v == "left" ? Side::left : Side::right;
      }
    } else if (key == "ptosis") {
      if (!value.is_boolean()) return make_error("findings: ptosis must be true or false");
      f.ptosis = value.get<bool>();
    } else if (key == "facial_palsy" || key == "sensory" || key == "dysarthria" || key == "best_gaze") {
      if (!value.is_number_integer()) return make_error(fmt::format("findings: {} must be a whole number", key));
      const int64_t wide = value.get<int64_t>();
      if (wide < -1000 || wide > 1000) return make_error(fmt::format("findings: {} is {}; out of its range", key, wide));
      const int v = static_cast<int>(wide);
      (key == "facial_palsy" ? f.facial_palsy : key == "sensory" ? f.sensory : key == "dysarthria" ? f.dysarthria : f.best_gaze) = v;
    } else {
      return make_error(fmt::format("findings: unknown key \"{}\"", key));
    }
  }
  if (auto s = validate_findings(f); !s) return s.error();
  return f;
}

nlohmann::json to_json(const Findings& f) {
  return {{"mode", to_string(f.mode)},        {"affected", to_string(f.affected)}, {"facial_palsy", f.facial_palsy},
          {"sensory", f.sensory},             {"dysarthria", f.dysarthria},        {"best_gaze", f.best_gaze},
          {"ptosis", f.ptosis}};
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

}  // namespace touchshell::patient
