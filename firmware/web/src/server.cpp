#include "touchshell/web/server.h"

#include <fmt/format.h>

#include <chrono>

#include "routes.h"
#include "touchshell/core/log.h"
#include "touchshell/web/request.h"
#include "touchshell/web/static_files.h"

namespace touchshell::web {
namespace {

spdlog::logger& logger() {
  static spdlog::logger& l = log::category("web");
  return l;
}

bool is_change(const std::string& method) { return method == "POST" || method == "PUT" || method == "DELETE" || method == "PATCH"; }

void serve_static(ServerState& state, const HttpRequest& request, HttpResponse& response) {
  if (request.method != "GET" && request.method != "HEAD") {
    response.set_header("Allow", "GET, HEAD");
    reply_json(response, ApiError{405, fmt::format("{} is not allowed on the panel's files", request.method)}.to_json(), 405);
    return;
  }
  const auto file = resolve_static(state.options.panel_root, request.path);
  if (!file) {
    reply_json(response, ApiError{404, fmt::format("no such file: {}", request.path)}.to_json(), 404);
    return;
  }
  auto bytes = read_whole_file(*file);
  if (!bytes) {
    reply_json(response, ApiError{500, bytes.error().message}.to_json(), 500);
    return;
  }
  response.set_content(std::move(*bytes), media_type(*file));
  response.set_header("Cache-Control", "no-cache");
}

void dispatch(ServerState& state, const HttpRequest& request, HttpResponse& response) {
  const std::string& path = request.path;
  if (path.rfind("/api/", 0) != 0) {
    serve_static(state, request, response);
    return;
  }
  std::string allow;
  for (const Route& route : api_routes()) {
    std::smatch match;
    if (!std::regex_match(path, match, route.regex)) continue;
    const bool same_method = route.method == request.method || (route.method == "GET" && request.method == "HEAD");
    if (!same_method) {
      allow += (allow.empty() ? "" : ", ") + route.method;
      continue;
    }
    try {
      std::optional<LoginSession> session;
      const std::string token = cookie_value(request.header("Cookie"), "ts_session");
      if (!token.empty()) session = state.sessions.find(token, state.now());
      if (route.access == Access::session) {
        if (!session) throw ApiError{401, "not logged in (log in first: POST /api/login)"};
        if (is_change(request.method) && !same_secret(request.header("X-CSRF-Token"), session->csrf)) {
          throw ApiError{403, "the X-CSRF-Token header is missing or wrong (it comes with the login)"};
        }
      }
      Call call{request, response, state, match, session ? &*session : nullptr};
      route.handler(call);
    } catch (const ApiError& e) {
      // A 503 is the box busy (too many streams or logins at once), not a fault.
      if (e.status == 503) {
        logger().warn("{} {}: {}", request.method, path, e.message);
      } else if (e.status >= 500) {
        logger().error("{} {}: {}", request.method, path, e.message);
      }
      reply_json(response, e.to_json(), e.status);
    } catch (const std::exception& e) {
      logger().error("{} {}: {}", request.method, path, e.what());
      reply_json(response, ApiError{500, std::string("internal error: ") + e.what()}.to_json(), 500);
    }
    return;
  }
  if (!allow.empty()) {
    response.set_header("Allow", allow);
    reply_json(response, ApiError{405, fmt::format("{} is not allowed on {} (allowed: {})", request.method, path, allow)}.to_json(), 405);
    return;
  }
  reply_json(response, ApiError{404, fmt::format("no such route: {} (GET /api/routes lists them)", path)}.to_json(), 404);
}

// Before a body is read. Only plain bodies of a declared length are read: a chunked or a
// compressed one could grow without bound, or be read two ways.
bool check_head(const ServerState& state, const HttpRequest& request, HttpResponse& response) {
  const std::string host = request.header("Host");
  if (!host_is_this_appliance(host, state.options.host_names)) {
    const std::string message = host.empty() ? "a Host header is required"
                                             : fmt::format("Host '{}' is not a name of this appliance; use its address, or add the name to "
                                                           "the board's web.hosts",
                                                           host);
    reply_json(response, ApiError{421, message}.to_json(), 421);
    return false;
  }
  if (request.has_header("Transfer-Encoding")) {
    reply_json(response, ApiError{411, "send the body with a Content-Length, not chunked"}.to_json(), 411);
    return false;
  }
  if (request.has_header("Content-Encoding")) {
    reply_json(response, ApiError{415, "compressed bodies are not accepted"}.to_json(), 415);
    return false;
  }
  // Two lengths are two readings of where this request ends (request smuggling behind a
  // proxy).
  if (request.header_count("Content-Length") > 1) {
    reply_json(response, ApiError{400, "more than one Content-Length"}.to_json(), 400);
    return false;
  }
  const bool may_have_body = request.method == "POST" || request.method == "PUT" || request.method == "PATCH";
  if (may_have_body && !request.has_header("Content-Length")) {
    reply_json(response, ApiError{411, "a Content-Length is required"}.to_json(), 411);
    return false;
  }
  return true;
}

}  // namespace

double ServerState::now() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

void reply_json(HttpResponse& response, const nlohmann::json& body, int status) {
  response.status = status;
  response.set_header("Cache-Control", "no-store");
  response.set_content(body.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace), "application/json");
}

struct WebServer::Impl {
  ServerState state;
  std::unique_ptr<HttpFront> front;
  bool stopped = false;
};

WebServer::WebServer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
WebServer::~WebServer() { stop(); }
int WebServer::port() const { return impl_->front->port(); }

std::string WebServer::setup_code() const {
  std::lock_guard lock(impl_->state.password_mutex);
  return impl_->state.setup_code;
}

Result<std::string> WebServer::reset_instructor_password() {
  ServerState& state = impl_->state;
  std::lock_guard lock(state.password_mutex);
  if (auto s = state.store->set_setting(kPasswordKey, nullptr); !s) return s.error();
  state.sessions.remove_all_but("");
  save_login_sessions(state);
  state.setup_code = state.options.setup_needs_code ? make_setup_code() : std::string();
  logger().warn("web: the instructor password was reset; every login session has ended");
  return state.setup_code;
}

Result<std::unique_ptr<WebServer>> WebServer::start(const ServerOptions& options, Appliance& appliance, store::Store& store, EventHub& events) {
  auto impl = std::make_unique<Impl>();
  impl->state.options = options;
  if (impl->state.options.panel_root.empty()) impl->state.options.panel_root = default_panel_root();
  impl->state.appliance = &appliance;
  impl->state.store = &store;
  impl->state.events = &events;
  ServerState* state = &impl->state;
  // Who was logged in before a restart still is (until their session's own end).
  if (auto stored = store.setting(kLoginSessionsKey); stored && *stored) {
    const size_t kept = state->sessions.restore(**stored, state->now(), static_cast<double>(store::wall_now()) / 1e9);
    if (kept > 0) logger().info("web: {} login session(s) kept from before the restart", kept);
  }
  if (options.setup_needs_code) {
    auto hash = store.setting(kPasswordKey);
    if (!hash) return hash.error();
    if (!*hash) state->setup_code = make_setup_code();
  }
  HttpFrontOptions front = options.front;
  front.bind = options.bind;
  front.port = options.port;
  front.max_body_bytes = options.max_body_bytes;
  // The usual headers on every reply: nothing from elsewhere, no framing, no sniffing.
  front.default_headers = {{"Content-Security-Policy", "default-src 'self'; img-src 'self' blob: data:; media-src 'self' blob:; frame-ancestors 'none'"},
                           {"X-Content-Type-Options", "nosniff"},
                           {"X-Frame-Options", "DENY"},
                           {"Referrer-Policy", "no-referrer"}};
  auto check = [state](const HttpRequest& request, HttpResponse& response) { return check_head(*state, request, response); };
  // Nothing the API answers is for a cache to keep (exports, pictures, sessions' records):
  // a shared computer's browser cache would hand them to the next person.
  auto handler = [state](const HttpRequest& request, HttpResponse& response) {
    dispatch(*state, request, response);
    // The panel's files set their own no-cache (serve_static).
    if (request.path.rfind("/api/", 0) == 0 && !response.has_header("Cache-Control")) response.set_header("Cache-Control", "no-store");
  };
  auto started = HttpFront::start(front, std::move(check), std::move(handler));
  if (!started) return started.error();
  impl->front = std::move(*started);
  logger().info("web: serving the panel from {} and the API on {}://{}:{}/", impl->state.options.panel_root.string(),
                front.tls_certificate_pem.empty() ? "http" : "https", options.bind, impl->front->port());
  return std::unique_ptr<WebServer>(new WebServer(std::move(impl)));
}

void WebServer::stop() {
  if (!impl_ || impl_->stopped) return;
  impl_->stopped = true;
  impl_->state.stopping = true;
  impl_->state.events->close();  // the event streams end
  impl_->front->stop();
  logger().info("web: stopped");
}

}  // namespace touchshell::web
