#include "touchshell/web/settings.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "touchshell/web/request.h"

namespace touchshell::web {

const std::vector<SettingSpec>& setting_specs() {
  static const std::vector<SettingSpec> specs = {
      {"preview_fps", false, 0.5, 10, 4, "New projector and camera pictures a second for the panel (each picture costs the box an encode)", false},
      {"jpeg_quality", true, 40, 95, 80, "JPEG quality of the panel's pictures", false},
      {"blend_s", false, 0.1, 3, 0.5, "Seconds over which the face blends into new findings", true},
      {"idle_life", true, 0, 1, 1, "Blinks, small eye movements and breathing between commands (1 on, 0 off: a still face)", false},
  };
  return specs;
}

nlohmann::json settings_schema_json() {
  nlohmann::json schema = nlohmann::json::array();
  for (const auto& s : setting_specs()) {
    schema.push_back({{"key", s.key}, {"type", s.integer ? "integer" : "number"}, {"min", s.min}, {"max", s.max}, {"default", s.fallback},
                      {"description", s.description}, {"needs_restart", s.needs_restart}});
  }
  return schema;
}

nlohmann::json settings_with_defaults(const nlohmann::json& current) {
  nlohmann::json values = nlohmann::json::object();
  for (const auto& s : setting_specs()) {
    const bool stored = current.is_object() && current.contains(s.key) && current.at(s.key).is_number();
    const double v = stored ? current.at(s.key).get<double>() : s.fallback;
    if (s.integer) {
      values[s.key] = static_cast<int64_t>(std::llround(v));
    } else {
      values[s.key] = v;
    }
  }
  return values;
}

SettingsChange apply_settings(const nlohmann::json& current, const nlohmann::json& patch) {
  SettingsChange change{settings_with_defaults(current), nlohmann::json::array()};
  // Everything is checked before anything is changed.
  for (const auto& [key, value] : patch.items()) {
    // An init-capture: clang 14 (the fuzzer build's) cannot capture a structured binding.
    const auto spec = std::find_if(setting_specs().begin(), setting_specs().end(), [&name = key](const SettingSpec& s) { return s.key == name; });
    if (spec == setting_specs().end()) throw ApiError{422, fmt::format("unknown setting '{}'", key), key};
    if (spec->integer ? !value.is_number_integer() : !value.is_number()) {
      throw ApiError{422, fmt::format("{} must be {} from {} to {}", key, spec->integer ? "an integer" : "a number", spec->min, spec->max), key};
    }
  }
  for (const auto& [key, value] : patch.items()) {
    const auto& spec = *std::find_if(setting_specs().begin(), setting_specs().end(), [&name = key](const SettingSpec& s) { return s.key == name; });
    const double asked = value.get<double>();
    const double kept = std::clamp(asked, spec.min, spec.max);
    if (kept != asked) {
      change.adjusted.push_back({{"key", key}, {"from", value}, {"to", kept},
                                 {"why", asked > spec.max ? fmt::format("at most {}", spec.max) : fmt::format("at least {}", spec.min)}});
    }
    if (spec.integer) {
      change.values[key] = static_cast<int64_t>(std::llround(kept));
    } else {
      change.values[key] = kept;
    }
  }
  return change;
}

}  // namespace touchshell::web
