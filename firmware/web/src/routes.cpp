// The API's routes: one table, one small handler each. docs/api.md documents every row.
#include "routes.h"

#include <fmt/format.h>
#include <fmt/chrono.h>

#include <algorithm>
#include <chrono>

#include "touchshell/web/request.h"
#include "touchshell/web/settings.h"
#include "touchshell/web/static_files.h"

namespace touchshell::web {

double seconds_of(Nanoseconds t) { return static_cast<double>(t) / 1e9; }

nlohmann::json body_of(Call& c) { return json_object_body(c.request.body, c.request.header("Content-Type")); }

void checked(const Status& s) {
  if (!s) throw ApiError{500, s.error().message};
}

std::vector<store::EventRecord> events_of(Call& c) {
  const int64_t id = id_parameter(c.params[1]);
  const auto sessions = checked(c.state.store->sessions());
  if (std::none_of(sessions.begin(), sessions.end(), [id](const auto& s) { return s.id == id; })) throw ApiError{404, fmt::format("no session {}", id)};
  return checked(c.state.store->events(id));
}

nlohmann::json event_json(const store::EventRecord& e) {
  return {{"t_s", seconds_of(e.t)}, {"kind", e.kind}, {"region", e.region}, {"mode", e.mode}, {"detail", e.detail}};
}

namespace {

constexpr const char* kSettingsKey = "panel.settings";
constexpr const char* kCookie = "ts_session";

}  // namespace

void save_login_sessions(ServerState& s) {
  std::lock_guard lock(s.sessions_store_mutex);
  checked(s.store->set_setting(kLoginSessionsKey, s.sessions.to_json(s.now(), static_cast<double>(store::wall_now()) / 1e9)));
}

namespace {

std::optional<std::string> stored_password_hash(ServerState& s) {
  auto v = checked(s.store->setting(kPasswordKey));
  if (!v || !v->is_string()) return std::nullopt;
  return v->get<std::string>();
}

void start_session(Call& c) {
  const LoginSession session = c.state.sessions.create(c.state.now());
  save_login_sessions(c.state);
  // Secure under TLS: the browser then never sends it over plain HTTP.
  const char* secure = c.state.options.front.tls_certificate_pem.empty() ? "" : "; Secure";
  c.response.set_header("Set-Cookie", fmt::format("{}={}; HttpOnly; SameSite=Strict; Path=/; Max-Age={}{}", kCookie, session.token, 12 * 3600, secure));
  reply_json(c.response, {{"csrf", session.csrf}});
}

std::string password_of(Call& c) {
  const nlohmann::json body = body_of(c);
  only_keys(body, {"password"});
  return string_field(body, "password", 1024);
}

void get_setup(Call& c) {
  std::lock_guard lock(c.state.password_mutex);
  const bool needed = !c.state.setup_code.empty();
  reply_json(c.response, {{"password_set", stored_password_hash(c.state).has_value()},
                          {"code_needed", needed},
                          {"code_shown", needed && c.state.appliance->setup_code_shown()},
                          {"button_pressed", needed && c.state.appliance->button_pressed_for_setup()}});
}

// Counts a guess (a password or a setup code) against the caller's address under the login
// limit, or refuses it with 429 and Retry-After; the address, for succeeded().
std::string count_attempt(Call& c, const char* what) {
  const std::string address = c.request.remote_addr;
  if (auto wait = c.state.limiter.attempt(address, c.state.now())) {
    c.response.set_header("Retry-After", fmt::format("{}", static_cast<int>(std::ceil(*wait))));
    throw ApiError{429, fmt::format("too many {}; try again in {:.0f} s", what, std::ceil(*wait))};
  }
  return address;
}

// Only the digits: "123 456" and "123456" are the same code.
std::string digits_of(const std::string& text) {
  std::string d;
  for (char ch : text) {
    if (ch >= '0' && ch <= '9') d += ch;
  }
  return d;
}

constexpr const char* kEveryAddress = "every address";  // setup_code_guesses' one key

// On a box on the network, whoever sets the first password must be at the box: the setup
// code is on its projector (and in its journal), and only while the projector shows it; or
// they held the box's button within the last minute (then any code, or none, will do).
// Called with the password mutex held.
void check_setup_code(Call& c, const nlohmann::json& body) {
  if (c.state.setup_code.empty()) return;
  if (c.state.appliance->button_pressed_for_setup()) return;
  if (!body.contains("code")) {
    throw ApiError{403, "this box needs its setup code (it is on the projector), or hold its button for 2 s first", "code"};
  }
  const std::string code = string_field(body, "code", 64);
  if (!c.state.appliance->setup_code_shown()) {
    c.response.set_header("Retry-After", "10");
    throw ApiError{503, "the setup code is not on the projector now (it is calibrating); set the password once it shows again"};
  }
  const std::string address = count_attempt(c, "wrong setup codes");
  if (auto wait = c.state.setup_code_guesses.attempt(kEveryAddress, c.state.now())) {
    c.response.set_header("Retry-After", fmt::format("{}", static_cast<int>(std::ceil(*wait))));
    throw ApiError{429, fmt::format("too many wrong setup codes from the network; try again in {:.0f} s", std::ceil(*wait))};
  }
  if (!same_secret(digits_of(code), digits_of(c.state.setup_code))) throw ApiError{403, "wrong setup code; it is on the projector", "code"};
  c.state.limiter.succeeded(address);
  c.state.setup_code_guesses.succeeded(kEveryAddress);
}

void post_setup(Call& c) {
  const nlohmann::json body = body_of(c);
  only_keys(body, {"password", "code"});
  const std::string password = string_field(body, "password", 1024);
  if (auto v = validate_new_password(password); !v) throw ApiError{422, v.error().message, "password"};
  std::lock_guard lock(c.state.password_mutex);
  if (stored_password_hash(c.state)) throw ApiError{409, "the instructor password is already set; log in instead"};
  check_setup_code(c, body);
  const std::string hash = checked(hash_password(password));
  checked(c.state.store->set_setting(kPasswordKey, hash));
  if (!c.state.setup_code.empty()) {
    c.state.setup_code.clear();
    c.state.appliance->setup_code_used();
  }
  start_session(c);
}

// Whether `password` is the instructor's, under the login limit of the caller's address
// and the password-check queue (429 or 503 otherwise); a right one forgets the address.
bool is_the_password(Call& c, const std::string& hash, const std::string& password) {
  const std::string address = count_attempt(c, "failed logins");
  const std::optional<bool> right = c.state.password_checks.run([&] { return verify_password(hash, password); });
  if (!right) {
    // The attempt still counts against this address (it was counted when it started).
    c.response.set_header("Retry-After", "1");
    throw ApiError{503, "too many logins at once; try again in a second"};
  }
  if (*right) c.state.limiter.succeeded(address);
  return *right;
}

void post_login(Call& c) {
  const std::string password = password_of(c);
  const auto hash = stored_password_hash(c.state);
  if (!hash) throw ApiError{409, "no instructor password is set yet; set one first (POST /api/setup)"};
  if (!is_the_password(c, *hash, password)) throw ApiError{401, "wrong password"};
  start_session(c);
}

// A new password, given the one in use: checked like a login (a session left open on a
// shared computer must not let anybody guess it freely), and every other session ends.
void post_password(Call& c) {
  const nlohmann::json body = body_of(c);
  only_keys(body, {"old", "new"});
  const std::string old_password = string_field(body, "old", 1024);
  const std::string new_password = string_field(body, "new", 1024);
  if (auto v = validate_new_password(new_password); !v) throw ApiError{422, v.error().message, "new"};
  std::lock_guard lock(c.state.password_mutex);
  const auto hash = stored_password_hash(c.state);
  if (!hash) throw ApiError{409, "no instructor password is set yet; set one first (POST /api/setup)"};
  if (!is_the_password(c, *hash, old_password)) throw ApiError{403, "the old password is wrong", "old"};
  checked(c.state.store->set_setting(kPasswordKey, checked(hash_password(new_password))));
  c.state.sessions.remove_all_but(c.session->token);
  save_login_sessions(c.state);
  reply_json(c.response, {{"changed", true}});
}

void get_session(Call& c) {
  if (c.session == nullptr) {
    reply_json(c.response, {{"logged_in", false}});
  } else {
    reply_json(c.response, {{"logged_in", true}, {"csrf", c.session->csrf}});
  }
}

void post_logout(Call& c) {
  c.state.sessions.remove(c.session->token);
  save_login_sessions(c.state);
  c.response.set_header("Set-Cookie", fmt::format("{}=; HttpOnly; SameSite=Strict; Path=/; Max-Age=0", kCookie));
  reply_json(c.response, nlohmann::json::object());
}

void get_routes(Call& c) {
  nlohmann::json list = nlohmann::json::array();
  for (const Route& r : api_routes()) {
    list.push_back({{"method", r.method}, {"path", r.pattern}, {"login", r.access == Access::session}, {"summary", r.summary}});
  }
  reply_json(c.response, list);
}

void get_status(Call& c) { reply_json(c.response, c.state.appliance->status()); }

void put_findings(Call& c) { reply_json(c.response, {{"findings", c.state.appliance->set_findings(body_of(c))}}); }

void get_responses(Call& c) { reply_json(c.response, c.state.appliance->responses()); }

void post_responses(Call& c) {
  const nlohmann::json body = body_of(c);
  only_keys(body, {"action", "line", "command"});
  const std::string action = string_field(body, "action", 64, "");
  const std::string line = string_field(body, "line", 64, "");
  const std::string command = string_field(body, "command", 64, "");
  if (static_cast<int>(!action.empty()) + static_cast<int>(!line.empty()) + static_cast<int>(!command.empty()) != 1) {
    throw ApiError{422, "give exactly one of action, line and command", action.empty() ? "action" : "line"};
  }
  c.state.appliance->respond(action, line, command);
  reply_json(c.response, {{"accepted", true}}, 202);
}

void post_look(Call& c) {
  const nlohmann::json body = body_of(c);
  only_keys(body, {"u", "v", "stop"});
  if (bool_field(body, "stop", false)) {
    if (body.contains("u") || body.contains("v")) throw ApiError{422, "give u and v, or stop, not both", "stop"};
    c.state.appliance->look_at(std::nullopt);
  } else {
    c.state.appliance->look_at(std::pair{number_field(body, "u", -1e5, 1e5), number_field(body, "v", -1e5, 1e5)});
  }
  reply_json(c.response, {{"accepted", true}}, 202);
}

void get_speech(Call& c) {
  auto wav = c.state.appliance->latest_speech_wav();
  if (!wav) throw ApiError{404, "the patient has not spoken yet"};
  c.response.set_header("Cache-Control", "no-store");
  c.response.set_content(std::move(*wav), "audio/wav");
}

void post_calibration(Call& c) {
  const nlohmann::json body = body_of(c);
  only_keys(body, {"cameras", "live"});
  const bool live = bool_field(body, "live", false);
  c.state.appliance->start_calibration(bool_field(body, "cameras", false) || live, live);
  reply_json(c.response, {{"started", true}}, 202);
}

void get_calibration(Call& c) { reply_json(c.response, c.state.appliance->calibration_progress()); }

bool is_picture_name(const std::string& name) {
  static const std::regex allowed("[a-z0-9_-]+\\.png");
  return std::regex_match(name, allowed);
}

std::vector<std::string> pictures_of(const store::CalibrationRecord& record) {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(std::filesystem::path(record.folder) / "pictures", ec)) {
    const std::string name = entry.path().filename().string();
    if (entry.is_regular_file(ec) && is_picture_name(name)) names.push_back(name);
  }
  std::sort(names.begin(), names.end());
  return names;
}

store::CalibrationRecord calibration_of(Call& c, int64_t id) {
  for (auto& r : checked(c.state.store->calibrations(c.state.appliance->shell()))) {
    if (r.id == id) return r;
  }
  throw ApiError{404, fmt::format("no calibration {} for shell '{}'", id, c.state.appliance->shell())};
}

void get_calibrations(Call& c) {
  nlohmann::json list = nlohmann::json::array();
  for (const auto& r : checked(c.state.store->calibrations(c.state.appliance->shell()))) {
    list.push_back({{"id", r.id}, {"status", store::to_string(r.status)}, {"created_s", seconds_of(r.created)}, {"metrics", r.metrics},
                    {"pictures", pictures_of(r)}});
  }
  reply_json(c.response, list);
}

void get_calibration_picture(Call& c) {
  const auto record = calibration_of(c, id_parameter(c.params[1]));
  const std::string name = c.params[2];
  if (!is_picture_name(name)) throw ApiError{404, fmt::format("no such picture: '{}'", name)};
  const auto names = pictures_of(record);
  if (std::find(names.begin(), names.end(), name) == names.end()) throw ApiError{404, fmt::format("calibration {} has no picture {}", record.id, name)};
  auto bytes = read_whole_file(std::filesystem::path(record.folder) / "pictures" / name);
  if (!bytes) throw ApiError{500, bytes.error().message};
  c.response.set_content(std::move(*bytes), "image/png");
}

void post_accept(Call& c) {
  only_keys(body_of(c), {});
  const auto record = calibration_of(c, id_parameter(c.params[1]));
  if (!record.metrics.value("ok", false)) throw ApiError{409, fmt::format("calibration {} did not pass its gates; it cannot be made active", record.id)};
  reply_json(c.response, c.state.appliance->activate_calibration(record.id));
}

void post_rollback(Call& c) {
  only_keys(body_of(c), {});
  reply_json(c.response, c.state.appliance->activate_calibration(std::nullopt));
}

void get_shells(Call& c) { reply_json(c.response, c.state.appliance->shells()); }

void put_shell(Call& c) {
  const nlohmann::json body = body_of(c);
  only_keys(body, {"name"});
  const std::string name = string_field(body, "name", 32, std::nullopt);
  reply_json(c.response, c.state.appliance->mount_shell(name));
}

void post_accuracy(Call& c) {
  const nlohmann::json body = body_of(c);
  only_keys(body, {"targets", "aim_noise_mm"});
  const int targets = int_field(body, "targets", 4, 100, 9);
  const double noise = number_field(body, "aim_noise_mm", 0, 5, 0.0);
  c.state.appliance->start_accuracy_test(targets, noise);
  reply_json(c.response, {{"started", true}}, 202);
}

void get_accuracy(Call& c) { reply_json(c.response, c.state.appliance->accuracy_test()); }

void delete_accuracy(Call& c) {
  c.state.appliance->stop_accuracy_test();
  reply_json(c.response, c.state.appliance->accuracy_test());
}

void get_accuracy_runs(Call& c) { reply_json(c.response, checked(c.state.store->accuracy_runs())); }

void get_sessions(Call& c) {
  nlohmann::json list = nlohmann::json::array();
  for (const auto& s : checked(c.state.store->sessions())) {
    list.push_back({{"id", s.id}, {"shell", s.shell}, {"started_s", seconds_of(s.started)},
                    {"ended_s", s.ended ? nlohmann::json(seconds_of(*s.ended)) : nlohmann::json(nullptr)}});
  }
  reply_json(c.response, list);
}

void get_session_events(Call& c) {
  nlohmann::json list = nlohmann::json::array();
  for (const auto& e : events_of(c)) list.push_back(event_json(e));
  reply_json(c.response, list);
}

std::string iso_time(Nanoseconds t) {
  const auto tp = std::chrono::sys_time<std::chrono::milliseconds>(std::chrono::milliseconds(t / 1'000'000));
  return fmt::format("{:%Y-%m-%dT%H:%M:%S}Z", tp);
}

void get_session_export(Call& c) {
  const auto events = events_of(c);
  const std::string format = c.request.has_param("format") ? c.request.param("format") : "csv";
  if (format != "csv" && format != "json") throw ApiError{422, fmt::format("format is '{}'; it must be csv or json", format), "format"};
  const std::string id = c.params[1];
  if (format == "json") {
    nlohmann::json list = nlohmann::json::array();
    for (const auto& e : events) list.push_back(event_json(e));
    c.response.set_header("Content-Disposition", fmt::format("attachment; filename=\"session-{}.json\"", id));
    c.response.set_content(list.dump(2), "application/json");
    return;
  }
  std::string csv = "time,kind,region,mode,detail\r\n";
  for (const auto& e : events) {
    csv += fmt::format("{},{},{},{},{}\r\n", iso_time(e.t), csv_field(e.kind), csv_field(e.region), csv_field(e.mode), csv_field(e.detail.dump()));
  }
  c.response.set_header("Content-Disposition", fmt::format("attachment; filename=\"session-{}.csv\"", id));
  c.response.set_content(csv, "text/csv; charset=utf-8");
}

nlohmann::json stored_settings(ServerState& s) {
  auto v = checked(s.store->setting(kSettingsKey));
  return v && v->is_object() ? *v : nlohmann::json::object();
}

void get_settings(Call& c) {
  reply_json(c.response, {{"values", settings_with_defaults(stored_settings(c.state))}, {"schema", settings_schema_json()}});
}

void put_settings(Call& c) {
  const nlohmann::json body = body_of(c);
  std::lock_guard lock(c.state.settings_mutex);
  const SettingsChange change = apply_settings(stored_settings(c.state), body);
  checked(c.state.store->set_setting(kSettingsKey, change.values));
  c.state.appliance->settings_changed(change.values);
  reply_json(c.response, {{"values", change.values}, {"adjusted", change.adjusted}});
}

void reply_jpeg(Call& c, Picture picture, int index) {
  auto jpeg = c.state.appliance->jpeg(picture, index);
  if (!jpeg) {
    throw ApiError{404, picture == Picture::camera             ? fmt::format("no picture from camera {}", index)
                        : picture == Picture::calibration_live ? std::string("no live camera calibration has run")
                                                               : std::string("no projector picture yet")};
  }
  c.response.set_header("Cache-Control", "no-store");
  c.response.set_content(std::move(*jpeg), "image/jpeg");
}

void get_preview(Call& c) { reply_jpeg(c, Picture::projector, 0); }
void get_calibration_live(Call& c) { reply_jpeg(c, Picture::calibration_live, 0); }

void get_camera_frame(Call& c) {
  const std::string text = c.params[1];
  if (text.empty() || text.size() > 3 || !std::all_of(text.begin(), text.end(), ::isdigit)) throw ApiError{404, fmt::format("no camera '{}'", text)};
  reply_jpeg(c, Picture::camera, std::stoi(text));
}

void post_sim_finger(Call& c) {
  if (!c.state.appliance->simulated()) throw ApiError{404, "the virtual finger exists only on sim boards"};
  const nlohmann::json body = body_of(c);
  only_keys(body, {"points", "hover"});
  const bool hover = bool_field(body, "hover", false);
  if (!body.contains("points") || !body["points"].is_array() || body["points"].empty() || body["points"].size() > 200) {
    throw ApiError{422, "points must be an array of 1 to 200 {u, v, t_s}", "points"};
  }
  std::vector<FingerPoint> points;
  double last_t = -1;
  for (size_t i = 0; i < body["points"].size(); ++i) {
    const auto& p = body["points"][i];
    const std::string where = fmt::format("points[{}]", i);
    if (!p.is_object()) throw ApiError{422, where + " must be an object {u, v, t_s}", where};
    try {
      only_keys(p, {"u", "v", "t_s"});
      FingerPoint f{number_field(p, "u", -1e5, 1e5), number_field(p, "v", -1e5, 1e5), number_field(p, "t_s", 0, 30, 0.0)};
      if (f.t_s < last_t) throw ApiError{422, "t_s must not go back in time", "t_s"};
      last_t = f.t_s;
      points.push_back(f);
    } catch (ApiError& e) {
      e.field = where + "." + e.field;
      e.message = where + ": " + e.message;
      throw;
    }
  }
  c.state.appliance->sim_finger(points, hover);
  reply_json(c.response, {{"accepted", true}}, 202);
}

// The live event stream of one logged-in client: a greeting with the state, then the hub's
// events as they come, a keep-alive comment after 15 s of quiet (for proxies and the
// browser's own timeout; the front notices a client that hangs up by itself), and the end
// with the server or with the session (logged out, expired).
class EventStreamReply : public ResponseStream {
 public:
  EventStreamReply(ServerState& state, std::shared_ptr<EventHub::Subscriber> subscriber, std::string greeting, std::string token)
      : state_(state), subscriber_(std::move(subscriber)), greeting_(std::move(greeting)), token_(std::move(token)), last_write_(state.now()) {}

  bool pull(std::string& out) override {
    const double now = state_.now();
    if (!greeting_.empty()) {
      out += greeting_;
      greeting_.clear();
      last_write_ = now;
      return true;
    }
    if (state_.stopping || !state_.sessions.find(token_, now)) return false;
    if (subscriber_->drain_into(out) > 0) {
      last_write_ = now;
      return true;
    }
    if (subscriber_->closed()) return false;
    if (now - last_write_ >= kKeepAliveS) {
      out += ": keep-alive\n\n";
      last_write_ = now;
    }
    return true;
  }
  void on_ready(std::function<void()> wake) override { subscriber_->set_waker(std::move(wake)); }
  void closed() override {
    subscriber_->set_waker(nullptr);
    state_.events->unsubscribe(subscriber_);
  }

 private:
  static constexpr double kKeepAliveS = 15;
  ServerState& state_;
  std::shared_ptr<EventHub::Subscriber> subscriber_;
  std::string greeting_, token_;
  double last_write_;
};

void get_events(Call& c) {
  const nlohmann::json first = c.state.appliance->status();
  auto subscriber = c.state.events->subscribe();
  if (!subscriber) throw ApiError{503, "too many event-stream clients; close one"};
  c.response.set_header("Cache-Control", "no-store");
  c.response.set_header("X-Accel-Buffering", "no");
  c.response.set_stream(std::make_shared<EventStreamReply>(c.state, std::move(subscriber),
                                                           sse_message("state", {{"state", first.value("state", "")}, {"reason", first.value("reason", "")}}),
                                                           c.session->token),
                        "text/event-stream");
}

std::regex regex_of(const std::string& pattern) {
  // "{name}" is one path segment; everything else is literal.
  std::string re;
  for (size_t i = 0; i < pattern.size(); ++i) {
    if (pattern[i] == '{') {
      i = pattern.find('}', i);
      re += "([^/]+)";
    } else if (std::string_view(".+*?()[]^$|\\").find(pattern[i]) != std::string_view::npos) {
      re += std::string("\\") + pattern[i];
    } else {
      re += pattern[i];
    }
  }
  return std::regex(re);
}

std::vector<Route> make_routes() {
  std::vector<Route> table = {
      {"GET", "/api/setup", Access::open, get_setup, "whether the instructor password is set"},
      {"POST", "/api/setup", Access::open, post_setup, "set the first instructor password, and log in"},
      {"POST", "/api/login", Access::open, post_login, "log in; rate-limited"},
      {"POST", "/api/password", Access::session, post_password, "change the instructor password, given the old one; other sessions end"},
      {"GET", "/api/session", Access::open, get_session, "whether this browser is logged in, and its CSRF token"},
      {"POST", "/api/logout", Access::session, post_logout, "log out"},
      {"GET", "/api/routes", Access::session, get_routes, "this table"},
      {"GET", "/api/status", Access::session, get_status, "state, findings, cameras, projector, calibration"},
      {"PUT", "/api/findings", Access::session, put_findings, "the patient's mode and NIHSS findings"},
      {"GET", "/api/responses", Access::session, get_responses, "the manual responses: actions and lines"},
      {"POST", "/api/responses", Access::session, post_responses, "trigger an action, a line or an exam command"},
      {"POST", "/api/look", Access::session, post_look, "\"follow my finger\": the patient's eyes to a projector pixel, or stop"},
      {"GET", "/api/speech/latest.wav", Access::session, get_speech, "the patient's last utterance"},
      {"POST", "/api/calibration", Access::session, post_calibration, "start a calibration"},
      {"GET", "/api/calibration", Access::session, get_calibration, "the running or last calibration's progress and result"},
      {"GET", "/api/calibration/live.jpg", Access::session, get_calibration_live,
       "the live camera calibration's view: each camera's frame, the corners found, the coverage"},
      {"GET", "/api/shells", Access::session, get_shells, "the board's shells, the mounted one, each one's active calibration"},
      {"PUT", "/api/shell", Access::session, put_shell, "mount another shell: training resumes on its calibration"},
      {"GET", "/api/calibrations", Access::session, get_calibrations, "the shell's calibrations, newest first"},
      {"GET", "/api/calibrations/{id}/pictures/{name}", Access::session, get_calibration_picture, "one of a calibration's pictures"},
      {"POST", "/api/calibrations/{id}/accept", Access::session, post_accept, "make a calibration the active one"},
      {"POST", "/api/calibrations/rollback", Access::session, post_rollback, "go back to the calibration active before"},
      {"POST", "/api/accuracy", Access::session, post_accuracy, "start an accuracy test"},
      {"GET", "/api/accuracy", Access::session, get_accuracy, "the running or last accuracy test"},
      {"DELETE", "/api/accuracy", Access::session, delete_accuracy, "stop the accuracy test"},
      {"GET", "/api/accuracy/runs", Access::session, get_accuracy_runs, "stored accuracy tests"},
      {"GET", "/api/sessions", Access::session, get_sessions, "training sessions, newest first"},
      {"GET", "/api/sessions/{id}/events", Access::session, get_session_events, "one session's events"},
      {"GET", "/api/sessions/{id}/export", Access::session, get_session_export, "one session as CSV or JSON"},
      {"GET", "/api/settings", Access::session, get_settings, "settings and their schema"},
      {"PUT", "/api/settings", Access::session, put_settings, "change settings"},
      {"GET", "/api/projector/preview.jpg", Access::session, get_preview, "the projector's picture"},
      {"GET", "/api/cameras/{index}/frame.jpg", Access::session, get_camera_frame, "a camera's newest frame"},
      {"POST", "/api/sim/finger", Access::session, post_sim_finger, "the virtual finger (sim boards)"},
      {"GET", "/api/events", Access::session, get_events, "the live event stream (SSE)"},
  };
  for (Route& r : training_routes()) table.push_back(std::move(r));
  for (Route& r : table) r.regex = regex_of(r.pattern);
  return table;
}

}  // namespace

const std::vector<Route>& api_routes() {
  static const std::vector<Route> table = make_routes();
  return table;
}

}  // namespace touchshell::web
