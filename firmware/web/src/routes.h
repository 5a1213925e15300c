#pragma once
// The API's route table (docs/api.md), shared by the server's dispatcher and GET /api/routes.

#include <httplib.h>

#include <functional>
#include <regex>
#include <string>
#include <vector>

#include "touchshell/store/store.h"
#include "touchshell/web/appliance.h"
#include "touchshell/web/auth.h"
#include "touchshell/web/event_stream.h"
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
  std::mutex password_mutex;  // setting the first password is check-then-write
  PasswordCheckGate password_checks;
  std::mutex settings_mutex;  // a change of settings is read-modify-write
  std::atomic<bool> stopping{false};
  double now() const;  // monotonic seconds (sessions, the limiter)
};

// Who may call a route: anybody (logging in), or a logged-in session; a change (POST, PUT,
// DELETE) by a session also needs its CSRF token.
enum class Access { open, session };

struct Call {
  const httplib::Request& request;
  httplib::Response& response;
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

// Writes `body` as the JSON reply.
void reply_json(httplib::Response& response, const nlohmann::json& body, int status = 200);

}  // namespace touchshell::web
