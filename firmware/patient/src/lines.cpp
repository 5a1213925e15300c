#include "touchshell/patient/patient.h"

#include <fmt/format.h>

#include <nlohmann/json.hpp>

namespace touchshell::patient {

PatientLines default_lines() {
  PatientLines l;
  l.touched = {{Region::forehead, "That's my forehead."},
               {Region::chin, "You're touching my chin."},
               {Region::eye_left, "Careful, that's my left eye."},
               {Region::eye_right, "Careful, that's my right eye."},
               {Region::cheek_left, "You're touching my left cheek."},
               {Region::cheek_right, "You're touching my right cheek."},
               {Region::nose, "That's my nose."},
               {Region::lip_upper, "That's my upper lip."},
               {Region::lip_lower, "That's my lower lip."},
               {Region::ear_left, "That's my left ear."},
               {Region::ear_right, "That's my right ear."}};
  l.named = {{"greeting", "Hello. Are you my nurse today?"},
             {"pain", "My head hurts. It really hurts."},
             {"confusion", "I'm sorry, where am I? I don't understand."},
             {"month", "It's December, I think."},
             {"age", "I'm sixty seven."},
             {"name", "My name is Sam Taylor."}};
  l.exam = {{"fingers_seen", "Yes, I can see two fingers."},
            {"fingers_unsure", "I think so... it's blurry over there."},
            {"fingers_unseen", "No. I can't see anything there."},
            {"month_wrong", "It's... June?"},
            {"age_wrong", "I'm forty, I think."}};
  return l;
}

namespace {

// The lines that are one string, by their JSON key.
std::string* single_line(PatientLines& l, const std::string& key) {
  if (key == "dull") return &l.dull;
  if (key == "both") return &l.both;
  if (key == "two") return &l.two;
  if (key == "duller") return &l.duller;
  return nullptr;
}

}  // namespace

Result<PatientLines> lines_from_json(const std::string& text) {
  const nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
  if (j.is_discarded()) return make_error("lines: not valid JSON");
  return lines_from_json(j);
}

Result<PatientLines> lines_from_json(const nlohmann::json& j) {
  if (!j.is_object()) return make_error("lines: not a JSON object");
  PatientLines l = default_lines();
  for (const auto& [key, value] : j.items()) {
    if (key == "touched" || key == "named" || key == "exam") {
      if (!value.is_object()) return make_error(fmt::format("lines: {} must be an object of strings", key));
      for (const auto& [k, v] : value.items()) {
        if (!v.is_string()) return make_error(fmt::format("lines: {}.{} must be a string", key, k));
        if (key == "named") {
          l.named[k] = v.get<std::string>();
        } else if (key == "exam") {
          if (!l.exam.contains(k)) return make_error(fmt::format("lines: exam.{}: not an exam answer (fingers_seen, fingers_unsure, fingers_unseen, month_wrong, age_wrong)", k));
          l.exam[k] = v.get<std::string>();
        } else {
          const auto r = region_from_id(k);
          if (!r || *r == Region::none) return make_error(fmt::format("lines: touched.{}: not a region", k));
          l.touched[*r] = v.get<std::string>();
        }
      }
    } else if (auto* line = single_line(l, key); line != nullptr) {
      if (!value.is_string()) return make_error(fmt::format("lines: {} must be a string", key));
      *line = value.get<std::string>();
    } else if (key == "repeat_s") {
      if (!value.is_number() || value.get<double>() < 0 || value.get<double>() > 600) return make_error("lines: repeat_s must be a number of seconds, 0 to 600");
      l.repeat_s = value.get<double>();
    } else {
      return make_error(fmt::format("lines: unknown key \"{}\"", key));
    }
  }
  return l;
}

}  // namespace touchshell::patient
