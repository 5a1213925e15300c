#pragma once
// The HTTP server inside touchshelld: the panel's static files, the JSON API of
// docs/api.md and the event stream, behind the HTTP front (http_front.h).

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "touchshell/core/result.h"
#include "touchshell/store/store.h"
#include "touchshell/web/appliance.h"
#include "touchshell/web/event_stream.h"
#include "touchshell/web/http_front.h"

namespace touchshell::web {

struct ServerOptions {
  std::string bind = "127.0.0.1";
  int port = 8080;  // 0: any free port (tests)
  std::filesystem::path panel_root;  // empty: default_panel_root()
  size_t max_body_bytes = 64 * 1024;
  // Whether the first password needs the setup code (docs/api.md, "Security"): on a box
  // that the network reaches. A new code is made at each start while no password is set.
  bool setup_needs_code = false;
  // The front's limits and TLS; its bind, port and body limit are the ones above.
  HttpFrontOptions front;
  // The names besides IP addresses and "localhost" a request's Host may give (the box's
  // host name, NAME.local, the board's web.hosts); any other is refused (DNS rebinding).
  std::vector<std::string> host_names;
};

class WebServer {
 public:
  // Binds (an error names the address when it cannot) and starts serving.
  static Result<std::unique_ptr<WebServer>> start(const ServerOptions& options, Appliance& appliance, store::Store& store, EventHub& events);
  ~WebServer();
  int port() const;
  // The setup code the first password needs ("123 456"), or "" when none is needed (a
  // password is set, or the box is not on the network). For the projector and the journal.
  std::string setup_code() const;
  // The instructor password's reset (the button held through the box's start): the password
  // and every login session are gone, and the next password is set as the first one was
  // (with a new setup code on a box on the network: the one returned). Bad storage leaves
  // the password as it was and says so.
  Result<std::string> reset_instructor_password();
  // Stops listening, ends the event streams and waits for the server's threads.
  void stop();

  struct Impl;

 private:
  explicit WebServer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace touchshell::web
