// The API's routes for running training: cases, the instructor's words, and the debrief of
// a session (the trainee's NIHSS, the score, the checklist, the exports, deleting it).
// docs/api.md documents every row.
#include <fmt/format.h>

#include <charconv>
#include <optional>

#include "routes.h"
#include "touchshell/patient/debrief.h"
#include "touchshell/web/debrief_export.h"

namespace touchshell::web {
namespace {

void post_say(Call& c) {
  const nlohmann::json body = body_of(c);
  only_keys(body, {"text"});
  const std::string text = string_field(body, "text", 500);
  if (text.find_first_not_of(" \t\r\n") == std::string::npos) throw ApiError{422, "text is empty; type what the patient should say", "text"};
  c.state.appliance->say(text);
  reply_json(c.response, {{"accepted", true}}, 202);
}

void get_cases(Call& c) { reply_json(c.response, c.state.appliance->cases()); }

void get_case(Call& c) { reply_json(c.response, c.state.appliance->case_state()); }

void post_case(Call& c) {
  const std::string action = c.params[1];
  const nlohmann::json body = body_of(c);
  std::string id;
  double speed = 1;
  if (action == "start") {
    only_keys(body, {"id", "speed"});
    id = string_field(body, "id", 64);
    speed = number_field(body, "speed", 0.1, 120, 1.0);  // the case's clock against real time
  } else {
    only_keys(body, {});
  }
  reply_json(c.response, c.state.appliance->case_control(action, id, speed));
}

// The session's log as the debrief reads it: times in seconds since the epoch.
std::vector<patient::SessionEntry> entries_of(const std::vector<store::EventRecord>& events) {
  std::vector<patient::SessionEntry> log;
  log.reserve(events.size());
  for (const store::EventRecord& e : events) log.push_back({seconds_of(e.t), e.kind, e.region, e.detail});
  return log;
}

// The case run `?run=N` names (0 the first), or none (the last); 404 past the session's runs.
std::optional<size_t> run_asked(Call& c, const std::vector<patient::SessionEntry>& log) {
  if (!c.request.has_param("run")) return std::nullopt;
  const std::string text = c.request.param("run");
  size_t run = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), run);
  if (ec != std::errc() || end != text.data() + text.size()) throw ApiError{422, fmt::format("run is '{}'; it must be a case run's number, 0 for the first", text), "run"};
  const size_t runs = patient::case_runs(log).size();
  if (run >= runs) throw ApiError{404, fmt::format("session {} has {} case runs; there is no run {}", c.params[1].str(), runs, run)};
  return run;
}

nlohmann::json debrief_json(Call& c, std::optional<size_t> run = std::nullopt) {
  const std::vector<patient::SessionEntry> log = entries_of(events_of(c));
  if (!run) run = run_asked(c, log);
  nlohmann::json j = patient::to_json(patient::debrief(log, run));
  j["session"] = id_parameter(c.params[1]);
  nlohmann::json runs = nlohmann::json::array();
  for (const patient::CaseRunInfo& r : patient::case_runs(log)) runs.push_back({{"run", r.run}, {"case_id", r.case_id}, {"title", r.title}, {"started_s", r.t_s}});
  j["runs"] = runs;  // the session's cases, for choosing one
  nlohmann::json items = nlohmann::json::array();
  for (const patient::NihssItem& i : patient::nihss_items()) items.push_back({{"id", i.id}, {"name", i.name}, {"top", i.top}});
  j["items"] = items;  // the form's items
  return j;
}

void get_debrief(Call& c) { reply_json(c.response, debrief_json(c)); }

void get_debrief_export(Call& c) {
  const std::string format = c.params[2];
  const std::string id = c.params[1];
  const std::vector<patient::SessionEntry> log = entries_of(events_of(c));
  const patient::Debrief d = patient::debrief(log, run_asked(c, log));
  if (format == "csv") {
    c.response.set_header("Content-Disposition", fmt::format("attachment; filename=\"debrief-{}.csv\"", id));
    c.response.set_content(debrief_csv(d), "text/csv; charset=utf-8");
  } else if (format == "html") {
    c.response.set_header("Content-Disposition", fmt::format("attachment; filename=\"debrief-{}.html\"", id));
    c.response.set_content(debrief_html(d, "touchshell session " + id), "text/html; charset=utf-8");
  } else {
    throw ApiError{404, fmt::format("no debrief as '{}' (csv or html)", format)};
  }
}

// The trainee's own NIHSS for a session, stored as one of its events, scored at once.
void put_nihss(Call& c) {
  const std::vector<patient::SessionEntry> log = entries_of(events_of(c));  // 404 for no such session, before anything is written
  const nlohmann::json body = body_of(c);
  only_keys(body, {"trainee", "items", "run"});
  const std::string trainee = string_field(body, "trainee", 80, "");
  if (!body.contains("items")) throw ApiError{422, "items is missing: the trainee's score per item ({\"1a\": 0, \"4\": 2, ...})", "items"};
  auto items = patient::nihss_from_json(body["items"]);
  if (!items) throw ApiError{422, items.error().message, "items"};
  // The case run it is for: as asked, else the session's last (the one just run).
  const size_t runs = patient::case_runs(log).size();
  nlohmann::json detail = {{"trainee", trainee}, {"items", *items}};
  std::optional<size_t> run;
  if (body.contains("run")) {
    if (runs == 0) throw ApiError{422, "this session ran no case; leave run out", "run"};
    run = static_cast<size_t>(int_field(body, "run", 0, static_cast<int>(runs) - 1));
  } else if (runs > 0) {
    run = runs - 1;
  }
  if (run) detail["run"] = *run;
  const int64_t session = id_parameter(c.params[1]);
  store::EventRecord r{0, session, store::wall_now(), "nihss", "none", "", std::move(detail)};
  checked(c.state.store->add_events(session, {r}));
  reply_json(c.response, debrief_json(c, run));
}

void delete_session(Call& c) {
  events_of(c);  // 404 for no such session
  const int64_t session = id_parameter(c.params[1]);
  if (c.state.appliance->running_session() == session) throw ApiError{409, fmt::format("session {} is the one training writes now; it can be deleted once training stops", session)};
  checked(c.state.store->delete_session(session));
  reply_json(c.response, {{"deleted", session}});
}

}  // namespace

std::vector<Route> training_routes() {
  return {
      {"POST", "/api/say", Access::session, post_say, "the patient says the instructor's words"},
      {"GET", "/api/cases", Access::session, get_cases, "the case library"},
      {"GET", "/api/case", Access::session, get_case, "the running case: its clock, steps and notes"},
      {"POST", "/api/case/{action}", Access::session, post_case, "start (a case's id and speed), pause, resume, next or end the case"},
      {"GET", "/api/sessions/{id}/debrief", Access::session, get_debrief, "a session's debrief (?run=N: its case run N): the trainee's score, the checklist, the timeline"},
      {"GET", "/api/sessions/{id}/debrief.{format}", Access::session, get_debrief_export, "the debrief as CSV or a printable page (html); ?run=N"},
      {"PUT", "/api/sessions/{id}/nihss", Access::session, put_nihss, "the trainee's own NIHSS for a session's case run"},
      {"DELETE", "/api/sessions/{id}", Access::session, delete_session, "delete a session and its events"},
  };
}

}  // namespace touchshell::web
