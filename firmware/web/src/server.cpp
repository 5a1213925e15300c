#include "touchshell/web/server.h"

#include <fmt/format.h>

#include <chrono>
#include <thread>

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

void serve_static(ServerState& state, const httplib::Request& request, httplib::Response& response) {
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

void dispatch(ServerState& state, const httplib::Request& request, httplib::Response& response) {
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
      const std::string token = cookie_value(request.get_header_value("Cookie"), "ts_session");
      if (!token.empty()) session = state.sessions.find(token, state.now());
      if (route.access == Access::session) {
        if (!session) throw ApiError{401, "not logged in (log in first: POST /api/login)"};
        if (is_change(request.method) && !same_secret(request.get_header_value("X-CSRF-Token"), session->csrf)) {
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

}  // namespace

double ServerState::now() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

void reply_json(httplib::Response& response, const nlohmann::json& body, int status) {
  response.status = status;
  response.set_header("Cache-Control", "no-store");
  response.set_content(body.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace), "application/json");
}

struct WebServer::Impl {
  ServerState state;
  httplib::Server server;
  std::thread thread;
  int port = 0;
  bool stopped = false;
};

WebServer::WebServer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
WebServer::~WebServer() { stop(); }
int WebServer::port() const { return impl_->port; }

Result<std::unique_ptr<WebServer>> WebServer::start(const ServerOptions& options, Appliance& appliance, store::Store& store, EventHub& events) {
  auto impl = std::make_unique<Impl>();
  impl->state.options = options;
  if (impl->state.options.panel_root.empty()) impl->state.options.panel_root = default_panel_root();
  impl->state.appliance = &appliance;
  impl->state.store = &store;
  impl->state.events = &events;
  ServerState* state = &impl->state;
  httplib::Server& server = impl->server;
  const int threads = options.threads;
  server.new_task_queue = [threads] { return new httplib::ThreadPool(static_cast<size_t>(threads)); };
  server.set_payload_max_length(options.max_body_bytes);
  server.set_keep_alive_timeout(5);
  server.set_read_timeout(10);
  server.set_write_timeout(10);
  // The usual headers on every reply: nothing from elsewhere, no framing, no sniffing.
  server.set_default_headers({{"Content-Security-Policy", "default-src 'self'; img-src 'self' blob: data:; media-src 'self' blob:; frame-ancestors 'none'"},
                              {"X-Content-Type-Options", "nosniff"},
                              {"X-Frame-Options", "DENY"},
                              {"Referrer-Policy", "no-referrer"}});
  // Before httplib reads a body: it limits only a declared Content-Length (0.11), so a
  // chunked or undeclared body, or a compressed one, could grow without bound. Only plain
  // bodies of a declared length are read.
  server.set_pre_routing_handler([state](const httplib::Request& request, httplib::Response& response) {
    const std::string host = request.get_header_value("Host");
    if (!host_is_this_appliance(host, state->options.host_names)) {
      const std::string message = host.empty() ? "a Host header is required"
                                               : fmt::format("Host '{}' is not a name of this appliance; use its address, or add the name to "
                                                             "the board's web.hosts",
                                                             host);
      reply_json(response, ApiError{421, message}.to_json(), 421);
      return httplib::Server::HandlerResponse::Handled;
    }
    if (request.has_header("Transfer-Encoding")) {
      reply_json(response, ApiError{411, "send the body with a Content-Length, not chunked"}.to_json(), 411);
      return httplib::Server::HandlerResponse::Handled;
    }
    if (request.has_header("Content-Encoding")) {
      reply_json(response, ApiError{415, "compressed bodies are not accepted"}.to_json(), 415);
      return httplib::Server::HandlerResponse::Handled;
    }
    // Two lengths are two readings of where this request ends (request smuggling behind a
    // proxy); httplib would take the first.
    if (request.get_header_value_count("Content-Length") > 1) {
      reply_json(response, ApiError{400, "more than one Content-Length"}.to_json(), 400);
      return httplib::Server::HandlerResponse::Handled;
    }
    const bool may_have_body = request.method == "POST" || request.method == "PUT" || request.method == "PATCH";
    if (may_have_body && !request.has_header("Content-Length")) {
      reply_json(response, ApiError{411, "a Content-Length is required"}.to_json(), 411);
      return httplib::Server::HandlerResponse::Handled;
    }
    return httplib::Server::HandlerResponse::Unhandled;
  });
  // Nothing the API answers is for a cache to keep (exports, pictures, sessions' records):
  // a shared computer's browser cache would hand them to the next person.
  const auto handler = [state](const httplib::Request& request, httplib::Response& response) {
    dispatch(*state, request, response);
    // The panel's files set their own no-cache (serve_static).
    if (request.path.rfind("/api/", 0) == 0 && !response.has_header("Cache-Control")) response.set_header("Cache-Control", "no-store");
  };
  server.Get(".*", handler).Post(".*", handler).Put(".*", handler).Delete(".*", handler).Patch(".*", handler).Options(".*", handler);
  // Errors that httplib answers itself (a body over the limit, a bad request line) get a
  // JSON body like ours.
  server.set_error_handler([](const httplib::Request&, httplib::Response& response) {
    if (!response.has_header("Cache-Control")) response.set_header("Cache-Control", "no-store");
    if (!response.body.empty()) return;
    const std::string message = response.status == 413 ? "the body is too large" : fmt::format("HTTP {}", response.status);
    response.set_content(nlohmann::json{{"error", message}}.dump(), "application/json");
  });
  int port = options.port;
  if (options.port == 0) {
    port = server.bind_to_any_port(options.bind);
    if (port < 0) return make_error(fmt::format("web: cannot listen on {} (any port)", options.bind));
  } else if (!server.bind_to_port(options.bind, options.port)) {
    return make_error(fmt::format("web: cannot listen on {}:{} (in use, or not an address of this machine?)", options.bind, options.port));
  }
  impl->port = port;
  impl->thread = std::thread([s = &server] { s->listen_after_bind(); });
  // stop() does nothing until the server runs: wait for it, so that a stop right after a
  // start cannot leave the listening thread behind.
  for (int i = 0; i < 500 && !server.is_running(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(2));
  logger().info("web: serving the panel from {} and the API on http://{}:{}/", impl->state.options.panel_root.string(), options.bind, port);
  return std::unique_ptr<WebServer>(new WebServer(std::move(impl)));
}

void WebServer::stop() {
  if (!impl_ || impl_->stopped) return;
  impl_->stopped = true;
  impl_->state.stopping = true;
  impl_->state.events->close();  // the event streams end
  impl_->server.stop();
  if (impl_->thread.joinable()) impl_->thread.join();
  logger().info("web: stopped");
}

}  // namespace touchshell::web
