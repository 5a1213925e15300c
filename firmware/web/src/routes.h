#pragma once
// The API's route table (docs/api.md), shared by the server's dispatcher and GET /api/routes.

#include <functional>
#include <regex>
#include <string>
#include <vector>

#include "touchshell/store/store.h"
#include "touchshell/web/appliance.h"
#include "touchshell/web/auth.h"
#include "touchshell/web/event_stream.h"
#include "touchshell/web/http.h"
#include "touchshell/web/request.h"
#include "touchshell/web/server.h"

namespace touchshell::web {

// Everything a handler may use. One per server.
struct ServerState {
  ServerOptions options;
  Appliance* appliance = nullptr;
  store::Store* store = nullptr;
  EventHub* events = nullptr;
  SessionTable sessions;
  LoginLimiter limiter;
  std::mutex password_mutex;  // setting the first password is check-then-write; guards setup_code
  std::string setup_code;     // "123 456" until the first password is set on a box that needs one
  // Wrong setup codes from every address together: the code has six digits, and a network
  // has more addresses than the per-address limit could hold back (10 a minute in all makes
  // guessing it take weeks; the code changes at every start too).
  LoginLimiter setup_code_guesses{10, 60, 1};
  PasswordCheckGate password_checks;
  std::mutex settings_mutex;  // a change of settings is read-modify-write
  std::mutex sessions_store_mutex;  // the stored sessions are written whole, one writer at a time
  std::atomic<bool> stopping{false};
  double now() const;  // monotonic seconds (sessions, the limiter)
};

// Who may call a route: anybody (logging in), or a logged-in session; a change (POST, PUT,
// DELETE) by a session also needs its CSRF token.
enum class Access { open, session };

struct Call {
  const HttpRequest& request;
  HttpResponse& response;
  ServerState& state;
  std::smatch& params;  // the pattern's groups
  const LoginSession* session = nullptr;
};

struct Route {
  Route(std::string m, std::string p, Access a, std::function<void(Call&)> h, std::string s)
      : method(std::move(m)), pattern(std::move(p)), access(a), handler(std::move(h)), summary(std::move(s)) {}
  std::string method;
  std::string pattern;  // documentation form: /api/sessions/{id}/events
  Access access;
  std::function<void(Call&)> handler;
  std::string summary;
  std::regex regex;  // compiled from the pattern
};

const std::vector<Route>& api_routes();

// The store's setting that holds the instructor's password hash.
inline constexpr const char* kPasswordKey = "instructor.password_hash";
// The store's setting that keeps the login sessions across a restart (hashed, auth.h).
inline constexpr const char* kLoginSessionsKey = "web.login_sessions";
// Writes the live sessions to the store (after a login, a logout, a password change).
void save_login_sessions(ServerState& state);

// Writes `body` as the JSON reply.
void reply_json(HttpResponse& response, const nlohmann::json& body, int status = 200);

// Shared by the handlers (routes.cpp, routes_training.cpp).
double seconds_of(Nanoseconds t);
nlohmann::json body_of(Call& c);  // the request's JSON object
template <class T>
T checked(Result<T> r) {  // the store's errors are the server's (500)
  if (!r) throw ApiError{500, r.error().message};
  return std::move(*r);
}
void checked(const Status& s);
std::vector<store::EventRecord> events_of(Call& c);  // session {id}'s events; 404 when there is none
nlohmann::json event_json(const store::EventRecord& e);

// routes_training.cpp: cases, the instructor's words, the debriefs.
std::vector<Route> training_routes();

}  // namespace touchshell::web
