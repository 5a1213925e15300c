#pragma once
// The settings the panel can change: a schema (key, range, default, what it does), and how
// a change is checked against it. Pure.

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace touchshell::web {

struct SettingSpec {
  std::string key;
  bool integer = false;
  double min = 0, max = 0, fallback = 0;
  std::string description;
  bool needs_restart = false;  // read when training next starts
};

const std::vector<SettingSpec>& setting_specs();
nlohmann::json settings_schema_json();

struct SettingsChange {
  nlohmann::json values;    // every setting after the change
  nlohmann::json adjusted;  // [{key, from, to, why}] for values brought into range
};

// `current`: the stored values (missing keys take their defaults). `patch`: the request's
// object. An unknown key or a value of the wrong type throws ApiError 422 naming the key,
// and then nothing is changed; a number out of range is clamped and reported.
SettingsChange apply_settings(const nlohmann::json& current, const nlohmann::json& patch);

// Every setting's value: the stored one, or its default.
nlohmann::json settings_with_defaults(const nlohmann::json& current);

}  // namespace touchshell::web
