#pragma once
// The HTTP front: libmicrohttpd reads and writes the network on one event-driven thread,
// and the handlers run on a small pool of their own. A slow or endless client therefore
// holds a socket and a little memory, never a thread. Limits (docs/api.md, "Security"):
// connections in all and per address, a deadline for the whole request head, the head's
// size (checked as it is read), a bounded queue for the handlers (a full one is 503 with
// Retry-After), and streams that end as soon as their client hangs up.

#include <functional>
#include <memory>
#include <string>

#include "touchshell/core/result.h"
#include "touchshell/web/http.h"

namespace touchshell::web {

struct HttpFrontOptions {
  std::string bind = "127.0.0.1";  // an IPv4 or IPv6 address
  int port = 8080;                 // 0: any free port
  int worker_threads = 8;          // handlers run here
  size_t max_waiting = 64;         // requests waiting for a worker; more are 503
  unsigned max_connections = 256;
  unsigned max_connections_per_address = 16;
  double request_deadline_s = 10;  // from a connection's start, or its last reply, to a whole request (head and body)
  unsigned idle_timeout_s = 10;    // a connection with nothing to read or write
  // Per connection, for the request head and buffers: a larger head is refused as it is read
  // (431), however many headers it has.
  size_t connection_memory_bytes = 32 * 1024;
  size_t max_body_bytes = 64 * 1024;  // a declared Content-Length over this is 413 before reading
  HttpHeaders default_headers;        // on every reply unless it sets the same header
  // TLS: both PEM, or both empty for plain HTTP.
  std::string tls_certificate_pem, tls_key_pem;
};

// The front's counters, for the status and the tests.
struct HttpFrontStats {
  uint64_t heads_cut = 0;        // connections closed at the head deadline
  uint64_t busy_refusals = 0;    // 503s for a full queue
  uint64_t streams_hung_up = 0;  // streams whose client hung up while they waited
  uint64_t waiting = 0;          // requests waiting for a worker now
};

class HttpFront {
 public:
  // Before a body is read: false refuses the request with `response` as filled.
  using HeadCheck = std::function<bool(const HttpRequest& head, HttpResponse& response)>;
  using Handler = std::function<void(const HttpRequest& request, HttpResponse& response)>;

  // Binds (an error names the address when it cannot) and starts serving.
  static Result<std::unique_ptr<HttpFront>> start(const HttpFrontOptions& options, HeadCheck check, Handler handler);
  ~HttpFront();
  int port() const;
  HttpFrontStats stats() const;
  // Stops accepting, finishes the handlers that run, ends the streams, closes everything.
  void stop();

  struct Impl;

 private:
  explicit HttpFront(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace touchshell::web
