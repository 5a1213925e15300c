#include "touchshell/patient/debrief.h"

#include <fmt/format.h>

#include <algorithm>
#include <set>

namespace touchshell::patient {

const std::vector<NihssItem>& nihss_items() {
  static const std::vector<NihssItem> items = {
      {"1a", "Level of consciousness", 3}, {"1b", "LOC questions", 2},  {"1c", "LOC commands", 2},      {"2", "Best gaze", 2},
      {"3", "Visual fields", 3},           {"4", "Facial palsy", 3},    {"8", "Sensory", 2},            {"9", "Best language", 3},
      {"10", "Dysarthria", 2},             {"11", "Extinction and inattention", 2}};
  return items;
}

NihssScores nihss_of(const Findings& raw) {
  const Findings f = effective(raw);
  return {{"1a", f.consciousness}, {"1b", f.questions},   {"1c", f.commands},  {"2", f.best_gaze},    {"3", f.visual_fields},
          {"4", f.facial_palsy},   {"8", f.sensory},      {"9", f.language},   {"10", f.dysarthria},  {"11", f.extinction}};
}

Result<NihssScores> nihss_from_json(const nlohmann::json& j) {
  if (!j.is_object()) return make_error("nihss: must be an object of item scores ({\"1a\": 0, \"4\": 2, ...})");
  NihssScores out;
  const auto& items = nihss_items();
  for (const auto& [k, v] : j.items()) {
    // An init-capture: clang 14 (the fuzzer build's) cannot capture a structured binding.
    const auto item = std::find_if(items.begin(), items.end(), [&name = k](const NihssItem& i) { return name == i.id; });
    if (item == items.end()) {
      std::vector<std::string> ids;
      for (const NihssItem& i : items) ids.emplace_back(i.id);
      return make_error(fmt::format("nihss: {}: not an item the head shows ({})", k, fmt::join(ids, ", ")));
    }
    if (!v.is_number_integer() || v.get<int64_t>() < 0 || v.get<int64_t>() > item->top) {
      return make_error(fmt::format("nihss: {} ({}) must be a whole number from 0 to {}", k, item->name, item->top));
    }
    out[k] = v.get<int>();
  }
  return out;
}

NihssResult score_nihss(const NihssScores& entered, const Findings& truth) {
  const NihssScores expected = nihss_of(truth);
  NihssResult r;
  for (const NihssItem& item : nihss_items()) {
    ItemResult ir{item.id, item.name, expected.at(item.id), std::nullopt, false};
    if (const auto e = entered.find(item.id); e != entered.end()) {
      ir.entered = e->second;
      ir.correct = e->second == ir.expected;
      r.entered_total += e->second;
    }
    r.expected_total += ir.expected;
    if (!ir.correct) r.missed.push_back(item.id);
    r.items.push_back(std::move(ir));
  }
  return r;
}

namespace {

bool is_case(const SessionEntry& e, const char* what) { return e.kind == "case" && e.detail.value("event", "") == what; }

// The findings of a mode_change entry; normal if it has none that read.
Findings findings_of(const SessionEntry& e) {
  if (!e.detail.contains("findings")) return {};
  auto f = findings_from_json(e.detail["findings"]);
  return f ? *f : Findings{};
}

std::string side_of(const SessionEntry& e) { return e.detail.value("side", ""); }

}  // namespace

std::vector<CaseRunInfo> case_runs(const std::vector<SessionEntry>& log) {
  std::vector<CaseRunInfo> runs;
  for (const SessionEntry& e : log) {
    if (is_case(e, "started")) runs.push_back({runs.size(), e.detail.value("id", ""), e.detail.value("title", ""), e.t_s});
  }
  return runs;
}

Debrief debrief(const std::vector<SessionEntry>& log, std::optional<size_t> run) {
  Debrief d;
  // The chosen case run's start (the last one unless told), its window (to the next run's
  // start) and its end, if it ended.
  std::vector<size_t> starts;
  for (size_t i = 0; i < log.size(); ++i) {
    if (is_case(log[i], "started")) starts.push_back(i);
  }
  const bool has_case = !starts.empty();
  size_t begin = 0, window_end = log.size();
  if (has_case) {
    d.run = run && *run < starts.size() ? *run : starts.size() - 1;
    begin = starts[*d.run];
    if (*d.run + 1 < starts.size()) window_end = starts[*d.run + 1];
  }
  size_t end_of_case = window_end;
  for (size_t i = begin; i < window_end && end_of_case == window_end; ++i) {
    if (is_case(log[i], "ended")) end_of_case = i;
  }
  const double t0 = has_case ? log[begin].t_s : (log.empty() ? 0 : log.front().t_s);
  const double case_end = end_of_case < log.size() ? log[end_of_case].t_s : 1e300;
  if (has_case) {
    d.case_id = log[begin].detail.value("id", "");
    d.case_title = log[begin].detail.value("title", "");
  }
  // An entry is this run's when it says so, or, saying no run, when it falls in its window.
  const auto is_ours = [&](const SessionEntry& e, bool in_window) {
    if (!d.run || !e.detail.contains("run") || !e.detail["run"].is_number_integer()) return in_window;
    return e.detail["run"].get<int64_t>() == static_cast<int64_t>(*d.run);
  };
  // The findings in force at each entry: the last change before it.
  Findings in_force;
  for (size_t i = 0; i < begin; ++i) {
    if (log[i].kind == "mode_change") in_force = findings_of(log[i]);
  }
  Findings at_case_end = in_force;
  std::set<std::string> sides, commands, lines;
  std::map<int, int> stimulus_touches;
  std::optional<double> both_sides_at, double_at;
  std::map<std::string, double> command_at, line_at;
  for (size_t i = begin; i < log.size(); ++i) {
    const SessionEntry& e = log[i];
    const double t = e.t_s - t0;
    const bool in_window = i < window_end;
    const bool in_case = in_window && e.t_s <= case_end;
    if (e.kind == "mode_change") {
      in_force = findings_of(e);
      if (in_case) at_case_end = in_force;
    }
    if (e.kind == "nihss" && is_ours(e, in_window)) {
      auto entered = nihss_from_json(e.detail.value("items", nlohmann::json::object()));
      if (entered) {
        NihssResult r = score_nihss(*entered, in_case ? in_force : at_case_end);
        r.at_s = t;
        if (!d.first_correct_s) {
          for (const ItemResult& item : r.items) {
            if (item.expected > 0 && item.correct) {
              d.first_correct_s = t;
              break;
            }
          }
        }
        d.score = std::move(r);
        d.trainee = e.detail.value("trainee", d.trainee);
      }
    }
    if (in_case && e.kind == "touched") {
      const std::string side = side_of(e);
      if (side == "left" || side == "right") sides.insert(side);
      if (!both_sides_at && sides.size() == 2) both_sides_at = t;
      if (const int s = e.detail.value("stimulus", 0); s > 0 && ++stimulus_touches[s] == 2 && !double_at) double_at = t;
    }
    if (in_case && e.kind == "command") command_at.try_emplace(e.detail.value("text", ""), t);
    if (in_case && e.kind == "manual" && e.detail.contains("line")) line_at.try_emplace(e.detail.value("line", ""), t);
    const bool on_timeline = e.kind == "nihss" ? is_ours(e, in_window) : in_window;
    if (on_timeline && e.kind != "touch" && e.kind != "response_finished") {  // the patient's view of a touch is "touched"
      SessionEntry shown = e;
      shown.t_s = t;
      d.timeline.push_back(std::move(shown));
    }
  }
  auto item = [](std::string id, std::string text, std::optional<double> at) { return ChecklistItem{std::move(id), std::move(text), at.has_value(), at}; };
  auto first_of = [](const std::map<std::string, double>& m, const char* key) -> std::optional<double> {
    const auto it = m.find(key);
    return it == m.end() ? std::nullopt : std::optional<double>(it->second);
  };
  auto both_of = [&](const std::map<std::string, double>& m, const char* a, const char* b) -> std::optional<double> {
    const auto x = first_of(m, a), y = first_of(m, b);
    return x && y ? std::optional<double>(std::max(*x, *y)) : std::nullopt;
  };
  d.checklist = {
      item("sensation_both_sides", "Sensation tested on both sides of the face", both_sides_at),
      item("double_stimulation", "Double simultaneous stimulation tried (two places at once)", double_at),
      item("show_teeth", "Asked to show the teeth (facial palsy, lower face)", first_of(command_at, "show_teeth")),
      item("raise_eyebrows", "Asked to raise the eyebrows (facial palsy, upper face)", first_of(command_at, "raise_eyebrows")),
      item("close_eyes_tightly", "Asked to close the eyes tightly (facial palsy, the eye; LOC commands)", first_of(command_at, "close_eyes_tightly")),
      item("visual_fields", "Visual fields tested on both sides (finger counts)", both_of(command_at, "fingers_left", "fingers_right")),
      item("questions", "Asked the month and the age (LOC questions)", both_of(line_at, "month", "age")),
      item("pupils", "Pupils tested with the pen light on both sides", both_of(command_at, "pen_light_left", "pen_light_right")),
  };
  return d;
}

namespace {

nlohmann::json opt(std::optional<double> v) { return v ? nlohmann::json(*v) : nlohmann::json(); }

}  // namespace

std::string timeline_text(const SessionEntry& e) {
  const nlohmann::json& d = e.detail;
  if (e.kind == "touched") return fmt::format("touched {} ({}): {}", e.region, d.value("side", ""), d.value("reason", ""));
  if (e.kind == "response_started") return fmt::format("said \"{}\"", d.value("text", ""));
  if (e.kind == "command") return fmt::format("command {}: {}", d.value("text", ""), d.value("reason", ""));
  if (e.kind == "mode_change") return fmt::format("findings: {}", d.contains("findings") ? d["findings"].dump() : "");
  if (e.kind == "manual") return d.contains("line") ? fmt::format("line {}", d.value("line", "")) : fmt::format("action {}", d.value("action", ""));
  if (e.kind == "say") return fmt::format("{}: \"{}\"", d.value("by", "instructor") == "case" ? "the case's line" : "the instructor's words", d.value("text", ""));
  if (e.kind == "nihss") return fmt::format("trainee's NIHSS entered ({})", d.value("trainee", ""));
  if (e.kind == "case") {
    const std::string what = d.value("event", "");
    if (what == "step") return fmt::format("step {}: {}", d.value("step", 0) + 1, d.value("label", ""));
    return fmt::format("case {}", what);
  }
  return e.kind;
}

nlohmann::json to_json(const Debrief& d) {
  nlohmann::json j = {{"case_id", d.case_id}, {"case_title", d.case_title}, {"trainee", d.trainee}, {"first_correct_s", opt(d.first_correct_s)},
                      {"run", d.run ? nlohmann::json(*d.run) : nlohmann::json()}};
  if (d.score) {
    nlohmann::json items = nlohmann::json::array();
    for (const ItemResult& i : d.score->items) {
      items.push_back({{"id", i.id}, {"name", i.name}, {"expected", i.expected}, {"entered", i.entered ? nlohmann::json(*i.entered) : nlohmann::json()}, {"correct", i.correct}});
    }
    j["score"] = {{"items", items}, {"expected_total", d.score->expected_total}, {"entered_total", d.score->entered_total},
                  {"missed", d.score->missed}, {"at_s", d.score->at_s}};
  } else {
    j["score"] = nullptr;
  }
  nlohmann::json checklist = nlohmann::json::array();
  for (const ChecklistItem& c : d.checklist) checklist.push_back({{"id", c.id}, {"text", c.text}, {"done", c.done}, {"at_s", opt(c.at_s)}});
  j["checklist"] = checklist;
  nlohmann::json timeline = nlohmann::json::array();
  for (const SessionEntry& e : d.timeline) timeline.push_back({{"t_s", e.t_s}, {"kind", e.kind}, {"region", e.region}, {"text", timeline_text(e)}});
  j["timeline"] = timeline;
  return j;
}

}  // namespace touchshell::patient
