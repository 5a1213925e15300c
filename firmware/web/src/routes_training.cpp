// The API's routes for running training: cases, the instructor's words, and the debrief of
// a session (the trainee's NIHSS, the score, the checklist, the exports, deleting it).
// docs/api.md documents every row.
#include <fmt/format.h>

// Before routes.h: Eigen's headers (which the patient's bring) do not compile after
// httplib.h's.
#include "touchshell/patient/debrief.h"
#include "touchshell/web/debrief_export.h"
// NOLINTNEXTLINE(llvm-include-order)
#include "routes.h"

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
  const nlohmann::json body = action == "start" ? body_of(c) : nlohmann::json::object();
  if (action != "start") only_keys(body_of(c), {});
  reply_json(c.response, c.state.appliance->case_control(action, body));
}

// The session's log as the debrief reads it: times in seconds since the epoch.
std::vector<patient::SessionEntry> entries_of(const std::vector<store::EventRecord>& events) {
  std::vector<patient::SessionEntry> log;
  log.reserve(events.size());
  for (const store::EventRecord& e : events) log.push_back({seconds_of(e.t), e.kind, e.region, e.detail});
  return log;
}

nlohmann::json debrief_json(Call& c) {
  nlohmann::json j = patient::to_json(patient::debrief(entries_of(events_of(c))));
  j["session"] = id_parameter(c.params[1]);
  nlohmann::json items = nlohmann::json::array();
  for (const patient::NihssItem& i : patient::nihss_items()) items.push_back({{"id", i.id}, {"name", i.name}, {"top", i.top}});
  j["items"] = items;  // the form's items
  return j;
}

void get_debrief(Call& c) { reply_json(c.response, debrief_json(c)); }

void get_debrief_export(Call& c) {
  const std::string format = c.params[2];
  const std::string id = c.params[1];
  const patient::Debrief d = patient::debrief(entries_of(events_of(c)));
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
  events_of(c);  // 404 for no such session, before anything is written
  const nlohmann::json body = body_of(c);
  only_keys(body, {"trainee", "items"});
  const std::string trainee = string_field(body, "trainee", 80, "");
  if (!body.contains("items")) throw ApiError{422, "items is missing: the trainee's score per item ({\"1a\": 0, \"4\": 2, ...})", "items"};
  auto items = patient::nihss_from_json(body["items"]);
  if (!items) throw ApiError{422, items.error().message, "items"};
  const int64_t session = id_parameter(c.params[1]);
  store::EventRecord r{0, session, store::wall_now(), "nihss", "none", "", {{"trainee", trainee}, {"items", *items}}};
  checked(c.state.store->add_events(session, {r}));
  reply_json(c.response, debrief_json(c));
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
      {"GET", "/api/sessions/{id}/debrief", Access::session, get_debrief, "a session's debrief: the trainee's score, the checklist, the timeline"},
      {"GET", "/api/sessions/{id}/debrief.{format}", Access::session, get_debrief_export, "the debrief as CSV or a printable page (html)"},
      {"PUT", "/api/sessions/{id}/nihss", Access::session, put_nihss, "the trainee's own NIHSS for a session"},
      {"DELETE", "/api/sessions/{id}", Access::session, delete_session, "delete a session and its events"},
  };
}

}  // namespace touchshell::web
