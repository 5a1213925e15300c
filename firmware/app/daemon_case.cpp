// The daemon, cases and the instructor's words: a case runs on the main loop beside
// training. Its start, steps and end are session records ("case"), its findings go the way
// the panel's do, its lines replace the patient's while it runs, and its triggers are the
// patient's own touched and command events.

#include <fmt/format.h>

#include <ctime>

#include "daemon_impl.h"

namespace touchshell::app {
namespace {

// The month now on the box's clock (local time), for the lines' {month}.
int month_now() {
  const std::time_t t = std::time(nullptr);
  std::tm local{};
  localtime_r(&t, &local);
  return local.tm_mon + 1;
}

nlohmann::json case_summary(const patient::Case& c) {
  return {{"id", c.id},
          {"title", c.title},
          {"goals", c.goals},
          {"patient", {{"name", c.patient.name}, {"age", c.patient.age}, {"history", c.patient.history}}},
          {"last_known_well_min", c.last_known_well_min},
          {"steps", c.steps.size()}};
}

}  // namespace

void Daemon::say(const std::string& text) {
  tasks_.run([&]() -> nlohmann::json {
    if (!training_) throw web::ApiError{409, fmt::format("the patient is not running (the appliance is {})", state_name())};
    if (accuracy_) throw web::ApiError{409, "an accuracy test is running; stop it first"};
    if (auto s = training_->say_text(text); !s) throw web::ApiError{409, s.error().message};
    return nullptr;
  });
}

Result<CaseLibrary> Daemon::case_library() const {
  return read_case_library(options_.cases_dir.empty() ? default_cases_dir() : options_.cases_dir);
}

nlohmann::json Daemon::cases() {
  auto library = case_library();
  if (!library) throw web::ApiError{500, library.error().message};
  nlohmann::json list = nlohmann::json::array();
  for (const patient::Case& c : library->cases) list.push_back(case_summary(c));
  return {{"cases", list}, {"problems", library->problems}};
}

nlohmann::json Daemon::case_state() {
  std::lock_guard lock(case_mutex_);
  return case_json_;
}

std::optional<int64_t> Daemon::running_session() {
  const nlohmann::json id = tasks_.run([&]() -> nlohmann::json { return training_ ? nlohmann::json(training_->session()) : nlohmann::json(); });
  return id.is_null() ? std::nullopt : std::optional<int64_t>(id.get<int64_t>());
}

nlohmann::json Daemon::case_control(const std::string& action, const std::string& id, double speed) {
  // The library is read here, on the web's thread: the main loop does no file I/O for it.
  std::optional<patient::Case> chosen;
  if (action == "start") {
    auto library = case_library();
    if (!library) throw web::ApiError{500, library.error().message};
    for (patient::Case& c : library->cases) {
      if (c.id == id) chosen = std::move(c);
    }
    if (!chosen) throw web::ApiError{422, fmt::format("no case '{}' (GET /api/cases lists them)", id), "id"};
  } else if (action != "pause" && action != "resume" && action != "next" && action != "end") {
    throw web::ApiError{404, fmt::format("no case action '{}' (start, pause, resume, next, end)", action)};
  }
  tasks_.run([&]() -> nlohmann::json {
    if (!training_) throw web::ApiError{409, fmt::format("a case needs the patient running (the appliance is {})", state_name())};
    if (accuracy_) throw web::ApiError{409, "an accuracy test is running; stop it first"};
    if (action == "start") {
      if (case_) throw web::ApiError{409, fmt::format("case '{}' is running; end it first", case_->running().id)};
      start_case_run(std::move(*chosen), speed);
      daemon_log().info("case '{}' started from the panel (speed {})", id, speed);
      return nullptr;
    }
    if (!case_) throw web::ApiError{409, "no case is running"};
    const Nanoseconds now = rig_now();
    if (action == "pause") {
      case_->pause(now);
      training_->record("case", {{"event", "paused"}, {"clock_s", case_->clock_s(now)}});
    } else if (action == "resume") {
      case_->resume(now);
      training_->record("case", {{"event", "resumed"}, {"clock_s", case_->clock_s(now)}});
    } else if (action == "next") {
      if (case_->finished()) throw web::ApiError{409, "the case has no step left; end it"};
      apply_case_actions(case_->next(now));
    } else {
      end_case("the panel");
      return nullptr;
    }
    publish_case();
    return nullptr;
  });
  return case_state();
}

void Daemon::start_case_run(patient::Case c, double speed) {
  const Nanoseconds now = rig_now();
  training_->set_lines(patient::filled_lines(c, month_now()));
  training_->record("case", {{"event", "started"}, {"id", c.id}, {"title", c.title}, {"speed", speed}, {"case", c.source}});
  case_notes_ = nlohmann::json::array();
  case_triggers_.clear();
  const patient::Findings start = c.start;
  case_.emplace(std::move(c), now, month_now(), speed);
  if (auto s = apply_findings(start, 0.5); !s) report_error("case: " + s.error().message);
  apply_case_actions(case_->tick(now));
  publish_case();
}

void Daemon::step_case() {
  if (!case_ || !training_) return;
  const Nanoseconds now = rig_now();
  std::vector<patient::CaseAction> actions;
  for (const auto& [kind, what] : case_triggers_) {
    std::vector<patient::CaseAction> some;
    if (kind == "touched") {
      if (const auto region = patient::region_from_id(what)) some = case_->touched(*region, now);
    } else {
      some = case_->command_given(what, now);
    }
    actions.insert(actions.end(), some.begin(), some.end());
  }
  case_triggers_.clear();
  for (patient::CaseAction& a : case_->tick(now)) actions.push_back(std::move(a));
  if (!actions.empty()) {
    apply_case_actions(actions);
    publish_case();
  }
}

void Daemon::apply_case_actions(const std::vector<patient::CaseAction>& actions) {
  const Nanoseconds now = rig_now();
  for (const patient::CaseAction& a : actions) {
    const patient::CaseStep& step = case_->running().steps[a.step];
    nlohmann::json record = {{"event", "step"}, {"step", a.step}, {"label", step.label}, {"clock_s", case_->clock_s(now)}};
    if (!a.note.empty()) {
      record["note"] = a.note;
      case_notes_.push_back({{"step", a.step}, {"clock_s", case_->clock_s(now)}, {"text", a.note}});
    }
    training_->record("case", record);
    daemon_log().info("case '{}': step {} ({})", case_->running().id, a.step + 1, step.label);
    if (a.findings) {
      // The blend is on the case's clock: a rehearsal at 30 times blends 30 times faster.
      if (auto s = apply_findings(*a.findings, a.blend_s / case_->speed()); !s) report_error("case: " + s.error().message);
    }
    // A line the patient cannot say now (unresponsive, mute, already speaking) is the
    // patient's state, not the case's fault: said in the log, and the case goes on.
    Status said;
    if (!a.say.empty()) said = training_->respond_line(a.say);
    if (!a.say_text.empty()) said = training_->say_text(a.say_text, "case");
    if (!said) daemon_log().info("case '{}': step {}: {}", case_->running().id, a.step + 1, said.error().message);
  }
}

void Daemon::end_case(const std::string& why) {
  if (!case_) return;
  const Nanoseconds now = rig_now();
  if (training_) {
    training_->record("case", {{"event", "ended"}, {"id", case_->running().id}, {"clock_s", case_->clock_s(now)}, {"by", why}});
    training_->set_lines(patient::default_lines());
  }
  daemon_log().info("case '{}' ended ({})", case_->running().id, why);
  nlohmann::json last = case_->state(now);
  last["notes"] = case_notes_;
  if (training_) last["session"] = training_->session();
  case_.reset();
  {
    std::lock_guard lock(case_mutex_);
    case_json_ = {{"running", false}, {"last", last}};
  }
  publish_case();
}

void Daemon::publish_case(bool to_stream) {
  nlohmann::json j;
  if (case_) {
    j = case_->state(rig_now());
    j["running"] = true;
    j["notes"] = case_notes_;
    if (training_) j["session"] = training_->session();
  } else {
    std::lock_guard lock(case_mutex_);
    j = case_json_;
  }
  if (to_stream) hub_.publish("case", j);
  std::lock_guard lock(case_mutex_);
  case_json_ = std::move(j);
}

}  // namespace touchshell::app
