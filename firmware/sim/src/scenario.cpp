#include "touchshell/sim/scenario.h"

#include <fmt/format.h>

#include <algorithm>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

namespace touchshell::sim {
namespace {

using nlohmann::json;

std::string shown(const json& v) {
  std::string s = v.dump();
  return s.size() > 40 ? s.substr(0, 37) + "..." : s;
}

Result<Target> parse_target(const json& at, const std::string& where) {
  if (!at.is_object() || at.size() != 1) {
    return make_error(fmt::format("{}: expected one of {{\"spot\": NAME}}, {{\"pro2\": [u, v]}} or "
                                  "{{\"rig_mm\": [x, y, z]}}, got {}", where, shown(at)));
  }
  const auto first = at.begin();
  const std::string key = first.key();
  const json& value = first.value();
  auto numbers = [&](size_t n) -> std::optional<std::vector<double>> {
    if (!value.is_array() || value.size() != n) return std::nullopt;
    std::vector<double> out;
    for (const auto& v : value) {
      if (!v.is_number()) return std::nullopt;
      out.push_back(v.get<double>());
    }
    return out;
  };
  if (key == "spot" && value.is_string()) return Target(SpotTarget{value.get<std::string>()});
  if (key == "pro2") {
    if (auto v = numbers(2)) return Target(Pro2Target{{(*v)[0], (*v)[1]}});
  }
  if (key == "rig_mm") {
    if (auto v = numbers(3)) return Target(RigTarget{{(*v)[0], (*v)[1], (*v)[2]}});
  }
  return make_error(fmt::format("{}.{}: expected {}, got {}", where, key,
                                key == "spot" ? "a spot name" : key == "pro2" ? "[u, v]" : key == "rig_mm" ? "[x, y, z]" : "spot, pro2 or rig_mm",
                                shown(value)));
}

}  // namespace

double Scenario::duration_s() const {
  double end = 0;
  for (const auto& a : actors) {
    if (!a.keys.empty()) end = std::max(end, a.keys.back().t_s);
  }
  return end;
}

Result<Scenario> parse_scenario(const json& document, const std::string& source) {
  auto error = [&](const std::string& field, const std::string& what) {
    return make_error(fmt::format("{}: {}: {}", source, field, what));
  };
  if (!document.is_object()) return make_error(fmt::format("{}: expected a JSON object", source));
  Scenario scenario;
  for (const auto& [key, value] : document.items()) {
    if (key != "seed" && key != "actors" && key != "description") return error(key, "unknown field");
  }
  if (document.contains("seed")) {
    if (!document["seed"].is_number_unsigned()) return error("seed", "expected a whole number >= 0");
    scenario.seed = document["seed"].get<uint64_t>();
  }
  if (!document.contains("actors") || !document["actors"].is_array()) {
    return error("actors", "missing; expected a list of fingers and palms");
  }
  const json& actors = document["actors"];
  for (size_t i = 0; i < actors.size(); ++i) {
    const std::string where = fmt::format("actors[{}]", i);
    const json& a = actors[i];
    if (!a.is_object()) return error(where, "expected an object");
    for (const auto& [key, value] : a.items()) {
      if (key != "name" && key != "kind" && key != "glove" && key != "keys") {
        return error(where + "." + key, "unknown field");
      }
    }
    Actor actor;
    for (const char* text_field : {"name", "kind"}) {
      if (a.contains(text_field) && !a[text_field].is_string()) {
        return error(where + "." + text_field, fmt::format("expected a string, got {}", shown(a[text_field])));
      }
    }
    actor.name = a.value("name", fmt::format("actor{}", i));
    const std::string kind = a.value("kind", "finger");
    if (kind == "finger") actor.kind = ActorKind::finger;
    else if (kind == "palm") actor.kind = ActorKind::palm;
    else return error(where + ".kind", fmt::format("unknown kind \"{}\" (use finger or palm)", kind));
    if (a.contains("glove")) {
      if (!a["glove"].is_boolean()) return error(where + ".glove", "expected true or false");
      actor.glove = a["glove"].get<bool>();
    }
    if (!a.contains("keys") || !a["keys"].is_array() || a["keys"].empty()) {
      return error(where + ".keys", "missing; expected a list of keys {\"t\": s, \"at\": ..., \"height_mm\": h}");
    }
    const json& keys = a["keys"];
    for (size_t k = 0; k < keys.size(); ++k) {
      const std::string kw = fmt::format("{}.keys[{}]", where, k);
      const json& key = keys[k];
      if (!key.is_object()) return error(kw, "expected an object");
      for (const auto& [name, value] : key.items()) {
        if (name != "t" && name != "at" && name != "height_mm") return error(kw + "." + name, "unknown field");
      }
      Key parsed;
      if (!key.contains("t") || !key["t"].is_number() || !(key["t"].get<double>() >= 0) ||
          key["t"].get<double>() > 1e6) {
        return error(kw + ".t", "missing; expected the time in seconds, 0 to 1e6");
      }
      parsed.t_s = key["t"].get<double>();
      if (!actor.keys.empty() && parsed.t_s <= actor.keys.back().t_s) {
        return error(kw + ".t", "keys must be in increasing time");
      }
      if (key.contains("at")) {
        auto target = parse_target(key["at"], kw + ".at");
        if (!target) return make_error(fmt::format("{}: {}", source, target.error().message));
        parsed.at = *target;
      } else if (k == 0) {
        return error(kw + ".at", "missing; the first key must say where the actor is");
      }
      if (key.contains("height_mm")) {
        if (!key["height_mm"].is_number() || key["height_mm"].get<double>() < 0 ||
            key["height_mm"].get<double>() > 500) {
          return error(kw + ".height_mm", "expected the height above the surface, 0 to 500 mm");
        }
        parsed.height_mm = key["height_mm"].get<double>();
      } else if (k == 0) {
        parsed.height_mm = 0.0;
      }
      actor.keys.push_back(std::move(parsed));
    }
    scenario.actors.push_back(std::move(actor));
  }
  return scenario;
}

Result<Scenario> load_scenario(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) return make_error(fmt::format("{}: cannot read the scenario file", path.string()));
  std::stringstream text;
  text << in.rdbuf();
  json document;
  try {
    document = json::parse(text.str());
  } catch (const json::parse_error& e) {
    return make_error(fmt::format("{}: invalid JSON: {}", path.string(), e.what()));
  }
  return parse_scenario(document, path.string());
}

}  // namespace touchshell::sim
