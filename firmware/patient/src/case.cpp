#include "touchshell/patient/case.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <initializer_list>

#include "touchshell/patient/exam.h"

namespace touchshell::patient {

const char* to_string(CaseTrigger::Kind k) {
  switch (k) {
    case CaseTrigger::Kind::time: return "time";
    case CaseTrigger::Kind::touch: return "touch";
    case CaseTrigger::Kind::command: return "command";
    case CaseTrigger::Kind::next: return "next";
  }
  return "?";
}

namespace {

double seconds_between(Nanoseconds a, Nanoseconds b) { return static_cast<double>(b - a) / 1e9; }

// A field's error: "<where>: <path>: <what>".
struct CaseError {
  std::string path, message;
};

void only_keys(const nlohmann::json& j, const std::string& path, std::initializer_list<const char*> keys) {
  for (const auto& [k, v] : j.items()) {
    // An init-capture: clang 14 (the fuzzer build's) cannot capture a structured binding.
    if (std::find_if(keys.begin(), keys.end(), [&name = k](const char* known) { return name == known; }) == keys.end()) {
      throw CaseError{path.empty() ? k : path + "." + k, fmt::format("unknown key (the keys are {})", fmt::join(keys, ", "))};
    }
  }
}

const nlohmann::json* member(const nlohmann::json& j, const char* key) {
  const auto it = j.find(key);
  return it == j.end() ? nullptr : &*it;
}

std::string text_at(const nlohmann::json& j, const char* key, const std::string& path, bool required, size_t max = 2000) {
  const nlohmann::json* v = member(j, key);
  const std::string at = path.empty() ? key : path + "." + key;
  if (v == nullptr) {
    if (required) throw CaseError{at, "missing (a string)"};
    return {};
  }
  if (!v->is_string()) throw CaseError{at, "must be a string"};
  const std::string s = v->get<std::string>();
  if (required && s.empty()) throw CaseError{at, "must not be empty"};
  if (s.size() > max) throw CaseError{at, fmt::format("longer than {} characters", max)};
  return s;
}

std::vector<std::string> texts_at(const nlohmann::json& j, const char* key, const std::string& path) {
  const nlohmann::json* v = member(j, key);
  const std::string at = path.empty() ? key : path + "." + key;
  std::vector<std::string> out;
  if (v == nullptr) return out;
  if (!v->is_array()) throw CaseError{at, "must be a list of strings"};
  for (size_t i = 0; i < v->size(); ++i) {
    if (!(*v)[i].is_string()) throw CaseError{fmt::format("{}[{}]", at, i), "must be a string"};
    out.push_back((*v)[i].get<std::string>());
  }
  return out;
}

double number_at(const nlohmann::json& j, const char* key, const std::string& path, double lo, double hi, double fallback, bool required = false) {
  const nlohmann::json* v = member(j, key);
  const std::string at = path.empty() ? key : path + "." + key;
  if (v == nullptr) {
    if (required) throw CaseError{at, fmt::format("missing (a number, {} to {})", lo, hi)};
    return fallback;
  }
  if (!v->is_number()) throw CaseError{at, fmt::format("must be a number, {} to {}", lo, hi)};
  const double d = v->get<double>();
  if (!(d >= lo && d <= hi)) throw CaseError{at, fmt::format("is {}; it must be {} to {}", d, lo, hi)};
  return d;
}

// The findings' keys over `base`; findings_from_json's own message says what is wrong.
Findings findings_at(const nlohmann::json& j, const std::string& path, const Findings& base) {
  std::string key;
  auto f = findings_from_json(j, base, &key);
  if (!f) {
    std::string message = f.error().message;
    if (message.rfind("findings: ", 0) == 0) message = message.substr(10);
    throw CaseError{key.empty() ? path : path + "." + key, message};
  }
  return *f;
}

CaseTrigger trigger_at(const nlohmann::json& step, const std::string& path, double after_s) {
  CaseTrigger t;
  int given = 0;
  if (member(step, "at_s") != nullptr) {
    ++given;
    t.kind = CaseTrigger::Kind::time;
    t.at_s = number_at(step, "at_s", path, 0, 24 * 3600, 0);
    if (t.at_s < after_s) throw CaseError{path + ".at_s", fmt::format("is {} s, before the step before it ({} s): steps come in order", t.at_s, after_s)};
  }
  if (member(step, "after_s") != nullptr) {
    ++given;
    t.kind = CaseTrigger::Kind::time;
    t.after_previous = true;
    t.at_s = number_at(step, "after_s", path, 0, 24 * 3600, 0);
  }
  if (member(step, "on_touch") != nullptr) {
    ++given;
    t.kind = CaseTrigger::Kind::touch;
    const std::string id = text_at(step, "on_touch", path, true);
    const auto region = region_from_id(id);
    if (!region || *region == Region::none) throw CaseError{path + ".on_touch", fmt::format("\"{}\" is not a region", id)};
    t.region = *region;
  }
  if (member(step, "on_command") != nullptr) {
    ++given;
    t.kind = CaseTrigger::Kind::command;
    t.command = text_at(step, "on_command", path, true);
    if (!exam_command_from_id(t.command)) {
      std::vector<std::string> ids;
      for (const ExamCommandInfo& c : exam_commands()) ids.emplace_back(c.id);
      throw CaseError{path + ".on_command", fmt::format("\"{}\" is not an exam command ({})", t.command, fmt::join(ids, ", "))};
    }
  }
  if (member(step, "on_next") != nullptr) {
    ++given;
    t.kind = CaseTrigger::Kind::next;
    t.label = text_at(step, "on_next", path, true, 60);
  }
  if (given != 1) throw CaseError{path, "needs exactly one of at_s, after_s, on_touch, on_command and on_next"};
  return t;
}

Case parse_case(const nlohmann::json& j, const std::string& id) {
  if (!j.is_object()) throw CaseError{"", "not a JSON object"};
  only_keys(j, "", {"title", "goals", "patient", "last_known_well_min", "findings", "lines", "steps"});
  Case c;
  c.id = id;
  c.source = j;
  c.title = text_at(j, "title", "", true, 120);
  c.goals = texts_at(j, "goals", "");
  const nlohmann::json* p = member(j, "patient");
  if (p == nullptr || !p->is_object()) throw CaseError{"patient", "missing (an object with name, age and history)"};
  only_keys(*p, "patient", {"name", "age", "history"});
  c.patient.name = text_at(*p, "name", "patient", true, 80);
  c.patient.age = static_cast<int>(number_at(*p, "age", "patient", 0, 120, 0, true));
  if (std::floor((*p)["age"].get<double>()) != (*p)["age"].get<double>()) throw CaseError{"patient.age", "must be a whole number of years"};
  c.patient.history = texts_at(*p, "history", "patient");
  c.last_known_well_min = number_at(j, "last_known_well_min", "", 0, 7 * 24 * 60, 0, true);
  c.start = member(j, "findings") != nullptr ? findings_at(j["findings"], "findings", Findings{}) : Findings{};
  c.lines = default_lines();
  if (const nlohmann::json* l = member(j, "lines"); l != nullptr) {
    auto lines = lines_from_json(*l);
    if (!lines) {
      std::string message = lines.error().message;
      if (message.rfind("lines: ", 0) == 0) message = message.substr(7);
      throw CaseError{"lines", message};
    }
    c.lines = std::move(*lines);
  }
  const nlohmann::json* steps = member(j, "steps");
  if (steps == nullptr || !steps->is_array()) throw CaseError{"steps", "missing (a list of steps)"};
  Findings in_force = c.start;
  double after_s = 0;
  for (size_t i = 0; i < steps->size(); ++i) {
    const std::string path = fmt::format("steps[{}]", i);
    const nlohmann::json& s = (*steps)[i];
    if (!s.is_object()) throw CaseError{path, "must be an object"};
    only_keys(s, path, {"label", "at_s", "after_s", "on_touch", "on_command", "on_next", "findings", "blend_s", "say", "say_text", "note"});
    CaseStep step;
    step.label = text_at(s, "label", path, true, 120);
    step.when = trigger_at(s, path, after_s);
    if (step.when.kind == CaseTrigger::Kind::time && !step.when.after_previous) after_s = step.when.at_s;
    if (member(s, "findings") != nullptr) {
      in_force = findings_at(s["findings"], path + ".findings", in_force);
      step.findings = in_force;
    }
    step.blend_s = number_at(s, "blend_s", path, 0, 3600, 0.5);
    step.say = text_at(s, "say", path, false, 60);
    if (!step.say.empty() && !c.lines.named.contains(step.say)) {
      std::vector<std::string> ids;
      for (const auto& [k, v] : c.lines.named) ids.push_back(k);
      throw CaseError{path + ".say", fmt::format("\"{}\" is not one of the case's lines ({})", step.say, fmt::join(ids, ", "))};
    }
    step.say_text = text_at(s, "say_text", path, false, 500);
    if (!step.say.empty() && !step.say_text.empty()) throw CaseError{path, "has both say and say_text; a step says one thing"};
    step.note = text_at(s, "note", path, false, 500);
    if (!step.findings && step.say.empty() && step.say_text.empty() && step.note.empty()) {
      throw CaseError{path, "does nothing: give it findings, say, say_text or a note"};
    }
    c.steps.push_back(std::move(step));
  }
  return c;
}

constexpr std::array<const char*, 12> kMonths = {"January", "February", "March",     "April",   "May",      "June",
                                                 "July",    "August",   "September", "October", "November", "December"};

void replace_all(std::string& s, const std::string& from, const std::string& to) {
  for (size_t at = s.find(from); at != std::string::npos; at = s.find(from, at + to.size())) s.replace(at, from.size(), to);
}

}  // namespace

Result<Case> case_from_json(const std::string& text, const std::string& id, const std::string& where) {
  const nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
  if (j.is_discarded()) return make_error(fmt::format("{}: not valid JSON", where));
  try {
    return parse_case(j, id);
  } catch (const CaseError& e) {
    return make_error(e.path.empty() ? fmt::format("{}: {}", where, e.message) : fmt::format("{}: {}: {}", where, e.path, e.message));
  }
}

std::string fill_fields(const std::string& text, const Case& c, int month) {
  std::string out = text;
  const std::string first = c.patient.name.substr(0, c.patient.name.find(' '));
  replace_all(out, "{name}", c.patient.name);
  replace_all(out, "{first_name}", first);
  replace_all(out, "{age}", std::to_string(c.patient.age));
  replace_all(out, "{month}", kMonths[static_cast<size_t>(std::clamp(month, 1, 12) - 1)]);
  return out;
}

PatientLines filled_lines(const Case& c, int month) {
  PatientLines l = c.lines;
  for (auto& [r, text] : l.touched) text = fill_fields(text, c, month);
  for (auto& [k, text] : l.named) text = fill_fields(text, c, month);
  for (auto& [k, text] : l.exam) text = fill_fields(text, c, month);
  for (std::string* s : {&l.dull, &l.both, &l.two, &l.duller}) *s = fill_fields(*s, c, month);
  return l;
}

CaseRun::CaseRun(Case c, Nanoseconds now, int month, double speed) : case_(std::move(c)), month_(month), speed_(speed), started_(now), findings_(case_.start) {}

double CaseRun::clock_s(Nanoseconds now) const {
  const Nanoseconds until = paused_at_ ? *paused_at_ : now;
  return std::max(0.0, seconds_between(started_, until) - paused_total_s_) * speed_ + skipped_s_;
}

void CaseRun::pause(Nanoseconds now) {
  if (!paused_at_) paused_at_ = now;
}

void CaseRun::resume(Nanoseconds now) {
  if (!paused_at_) return;
  paused_total_s_ += seconds_between(*paused_at_, now);
  paused_at_.reset();
}

CaseAction CaseRun::fire(Nanoseconds now) {
  const CaseStep& s = case_.steps[done_];
  CaseAction a;
  a.step = done_;
  if (s.findings) {
    findings_ = *s.findings;
    a.findings = findings_;
  }
  a.blend_s = s.blend_s;
  a.say = s.say;
  a.say_text = s.say_text.empty() ? "" : fill_fields(s.say_text, case_, month_);
  a.note = s.note;
  came_at_s_.push_back(clock_s(now));
  ++done_;
  return a;
}

double CaseRun::due_at_s(size_t step) const {
  const CaseTrigger& w = case_.steps[step].when;
  return w.after_previous && step > 0 ? came_at_s_[step - 1] + w.at_s : w.at_s;
}

std::vector<CaseAction> CaseRun::tick(Nanoseconds now) {
  std::vector<CaseAction> out;
  while (!paused() && !finished() && case_.steps[done_].when.kind == CaseTrigger::Kind::time && clock_s(now) >= due_at_s(done_)) {
    out.push_back(fire(now));
  }
  return out;
}

std::vector<CaseAction> CaseRun::triggered(const std::function<bool(const CaseTrigger&)>& matches, Nanoseconds now) {
  if (paused() || finished() || !matches(case_.steps[done_].when)) return {};
  std::vector<CaseAction> out{fire(now)};
  for (CaseAction& a : tick(now)) out.push_back(std::move(a));
  return out;
}

std::vector<CaseAction> CaseRun::touched(Region region, Nanoseconds now) {
  return triggered([&](const CaseTrigger& w) { return w.kind == CaseTrigger::Kind::touch && w.region == region; }, now);
}

std::vector<CaseAction> CaseRun::command_given(const std::string& command, Nanoseconds now) {
  return triggered([&](const CaseTrigger& w) { return w.kind == CaseTrigger::Kind::command && w.command == command; }, now);
}

std::vector<CaseAction> CaseRun::next(Nanoseconds now) {
  if (finished()) return {};
  const CaseTrigger& w = case_.steps[done_].when;
  // A timed step brought early moves the clock to it, so the steps after it keep their spacing.
  if (w.kind == CaseTrigger::Kind::time) skipped_s_ += std::max(0.0, due_at_s(done_) - clock_s(now));
  std::vector<CaseAction> out{fire(now)};
  for (CaseAction& a : tick(now)) out.push_back(std::move(a));
  return out;
}

nlohmann::json CaseRun::state(Nanoseconds now) const {
  const double since = since_last_known_well_s(now);
  nlohmann::json steps = nlohmann::json::array();
  for (size_t i = 0; i < case_.steps.size(); ++i) {
    const CaseStep& s = case_.steps[i];
    nlohmann::json j = {{"label", s.label}, {"when", to_string(s.when.kind)}};
    if (s.when.kind == CaseTrigger::Kind::time) j[s.when.after_previous ? "after_s" : "at_s"] = s.when.at_s;
    if (s.when.kind == CaseTrigger::Kind::touch) j["on_touch"] = region_id(s.when.region);
    if (s.when.kind == CaseTrigger::Kind::command) j["on_command"] = s.when.command;
    if (s.when.kind == CaseTrigger::Kind::next) j["on_next"] = s.when.label;
    if (!s.note.empty()) j["note"] = s.note;
    j["came_at_s"] = i < came_at_s_.size() ? nlohmann::json(came_at_s_[i]) : nlohmann::json();
    steps.push_back(std::move(j));
  }
  return {{"id", case_.id},
          {"title", case_.title},
          {"goals", case_.goals},
          {"patient", {{"name", case_.patient.name}, {"age", case_.patient.age}, {"history", case_.patient.history}}},
          {"paused", paused()},
          {"speed", speed_},
          {"clock_s", clock_s(now)},
          {"since_last_known_well_s", since},
          {"window_left_s", kThrombolysisWindowS - since},
          {"steps_done", done_},
          {"finished", finished()},
          {"steps", steps}};
}

}  // namespace touchshell::patient
