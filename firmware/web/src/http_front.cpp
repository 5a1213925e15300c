#include "touchshell/web/http_front.h"

#include <arpa/inet.h>
#include <fmt/format.h>
#include <microhttpd.h>
#include <netinet/in.h>
#include <nlohmann/json.hpp>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <deque>
#include <mutex>
#include <set>
#include <thread>
#include <vector>

#include "touchshell/core/log.h"

namespace touchshell::web {
namespace {

spdlog::logger& logger() {
  static spdlog::logger& l = log::category("web");
  return l;
}

double seconds_now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

// One socket, watched for the request deadline. `fd` is a dup of libmicrohttpd's socket:
// shutting the dup down ends the connection, and because the number is ours it cannot have
// been reused by another connection after libmicrohttpd closed its own.
struct SocketWatch {
  int fd = -1;
  double request_since = 0;  // the connection's start, or its last reply
  bool request_done = false;  // head and body are in
  bool cut = false;
};

enum class Step { body, working, answer };

// One request on its way through the front.
struct Exchange {
  HttpFront::Impl* front = nullptr;
  MHD_Connection* connection = nullptr;
  HttpRequest request;
  HttpResponse response;
  Step step = Step::body;
  bool too_large = false;
  int fd = -1;  // libmicrohttpd's socket, for a stream's hang-up check
  // A stream's state.
  std::mutex mutex;
  bool suspended = false;
  bool completed = false;
  bool client_gone = false;
  bool ended = false;
  std::string pending;
};

HttpResponse json_refusal(int status, const std::string& message) {
  HttpResponse r;
  r.status = status;
  r.set_header("Cache-Control", "no-store");
  r.set_content(nlohmann::json{{"error", message}}.dump(), "application/json");
  return r;
}

}  // namespace

struct HttpFront::Impl {
  HttpFrontOptions options;
  HeadCheck check;
  Handler handler;
  MHD_Daemon* daemon = nullptr;
  MHD_socket listen_socket = MHD_INVALID_SOCKET;
  int port = 0;

  std::mutex jobs_mutex;
  std::condition_variable jobs_ready;
  std::deque<std::shared_ptr<Exchange>> jobs;
  std::vector<std::thread> workers;
  bool workers_stopping = false;

  std::mutex watch_mutex;
  std::set<SocketWatch*> sockets;
  std::vector<std::weak_ptr<Exchange>> streams;
  std::thread ticker;
  std::mutex ticker_mutex;
  std::condition_variable ticker_wake;
  std::atomic<bool> stopping{false};

  std::atomic<uint64_t> heads_cut{0}, busy_refusals{0}, streams_hung_up{0};
  bool stopped = false;
};

namespace {

using Impl = HttpFront::Impl;

void wake(Exchange& x) {
  std::lock_guard lock(x.mutex);
  if (!x.suspended || x.completed) return;
  x.suspended = false;
  MHD_resume_connection(x.connection);
}

ssize_t read_stream(void* cls, uint64_t, char* buffer, size_t max) {
  Exchange& x = *static_cast<Exchange*>(cls);
  std::lock_guard lock(x.mutex);
  if (x.pending.empty() && !x.ended) {
    if (x.front->stopping || x.client_gone || !x.response.stream->pull(x.pending)) x.ended = true;
  }
  if (!x.pending.empty()) {
    const size_t n = std::min(max, x.pending.size());
    std::memcpy(buffer, x.pending.data(), n);
    x.pending.erase(0, n);
    return static_cast<ssize_t>(n);
  }
  if (x.ended) return MHD_CONTENT_READER_END_OF_STREAM;
  // Nothing yet: off the event loop until wake() (a new event, the ticker's second).
  x.suspended = true;
  MHD_suspend_connection(x.connection);
  return 0;
}

MHD_Result queue_response(Impl& front, MHD_Connection* connection, const HttpResponse& r, Exchange* stream_exchange) {
  MHD_Response* m = r.stream ? MHD_create_response_from_callback(MHD_SIZE_UNKNOWN, 16 * 1024, &read_stream, stream_exchange, nullptr)
                             : MHD_create_response_from_buffer(r.body.size(), const_cast<char*>(r.body.data()), MHD_RESPMEM_MUST_COPY);
  if (!m) return MHD_NO;
  for (const auto& [name, value] : front.options.default_headers) {
    if (!r.has_header(name)) MHD_add_response_header(m, name.c_str(), value.c_str());
  }
  for (const auto& [name, value] : r.headers) MHD_add_response_header(m, name.c_str(), value.c_str());
  const MHD_Result result = MHD_queue_response(connection, static_cast<unsigned>(r.status), m);
  MHD_destroy_response(m);
  return result;
}

SocketWatch* watch_of(MHD_Connection* connection) {
  const MHD_ConnectionInfo* info = MHD_get_connection_info(connection, MHD_CONNECTION_INFO_SOCKET_CONTEXT);
  return info ? static_cast<SocketWatch*>(info->socket_context) : nullptr;
}

void mark_request_done(Impl& front, MHD_Connection* connection, bool done) {
  SocketWatch* w = watch_of(connection);
  if (!w) return;
  std::lock_guard lock(front.watch_mutex);
  w->request_done = done;
  if (!done) w->request_since = seconds_now();
}

std::string address_of(MHD_Connection* connection) {
  const MHD_ConnectionInfo* info = MHD_get_connection_info(connection, MHD_CONNECTION_INFO_CLIENT_ADDRESS);
  if (!info || !info->client_addr) return "";
  char text[INET6_ADDRSTRLEN] = {};
  const sockaddr* a = info->client_addr;
  if (a->sa_family == AF_INET) {
    inet_ntop(AF_INET, &reinterpret_cast<const sockaddr_in*>(a)->sin_addr, text, sizeof text);
  } else if (a->sa_family == AF_INET6) {
    inet_ntop(AF_INET6, &reinterpret_cast<const sockaddr_in6*>(a)->sin6_addr, text, sizeof text);
  }
  return text;
}

MHD_Result add_header(void* cls, MHD_ValueKind, const char* key, const char* value) {
  static_cast<HttpHeaders*>(cls)->emplace_back(key, value ? value : "");
  return MHD_YES;
}

MHD_Result add_param(void* cls, MHD_ValueKind, const char* key, const char* value) {
  static_cast<std::map<std::string, std::string>*>(cls)->emplace(key, value ? value : "");  // a repeated one: the first
  return MHD_YES;
}

// The head is in: check it before any body is read.
MHD_Result begin(Impl& front, MHD_Connection* connection, const char* url, const char* method, void** con_cls) {
  auto x = std::make_shared<Exchange>();
  x->front = &front;
  x->connection = connection;
  x->request.method = method;
  x->request.path = url;
  x->request.remote_addr = address_of(connection);
  MHD_get_connection_values(connection, MHD_HEADER_KIND, &add_header, &x->request.headers);
  MHD_get_connection_values(connection, MHD_GET_ARGUMENT_KIND, &add_param, &x->request.params);
  *con_cls = new std::shared_ptr<Exchange>(x);
  HttpResponse refusal;
  bool accepted = !front.check || front.check(x->request, refusal);
  if (accepted && x->request.has_header("Content-Length")) {
    const std::string length = x->request.header("Content-Length");
    char* end = nullptr;
    const unsigned long long declared = std::strtoull(length.c_str(), &end, 10);
    if (length.empty() || *end != '\0') {
      refusal = json_refusal(400, "the Content-Length is not a number");
      accepted = false;
    } else if (declared > front.options.max_body_bytes) {
      refusal = json_refusal(413, fmt::format("the body is too large (at most {} bytes)", front.options.max_body_bytes));
      accepted = false;
    }
  }
  if (accepted) return MHD_YES;
  x->step = Step::answer;
  mark_request_done(front, connection, true);
  refusal.stream.reset();
  return queue_response(front, connection, refusal, nullptr);
}

MHD_Result on_request(void* cls, MHD_Connection* connection, const char* url, const char* method, const char*, const char* upload,
                      size_t* upload_size, void** con_cls) {
  Impl& front = *static_cast<Impl*>(cls);
  auto* holder = static_cast<std::shared_ptr<Exchange>*>(*con_cls);
  if (!holder) return begin(front, connection, url, method, con_cls);
  Exchange& x = **holder;
  if (*upload_size > 0) {
    if (x.request.body.size() + *upload_size > front.options.max_body_bytes) {
      x.too_large = true;
    } else {
      x.request.body.append(upload, *upload_size);
    }
    *upload_size = 0;
    return MHD_YES;
  }
  if (x.step == Step::body) {
    mark_request_done(front, connection, true);
    if (x.too_large) {
      x.step = Step::answer;
      return queue_response(front, connection, json_refusal(413, "the body is too large"), nullptr);
    }
    {
      std::lock_guard lock(front.jobs_mutex);
      if (!front.workers_stopping && front.jobs.size() < front.options.max_waiting) {
        x.step = Step::working;
        front.jobs.push_back(*holder);
        // Suspended under the lock, so that the worker's resume comes after it.
        MHD_suspend_connection(connection);
      }
    }
    if (x.step == Step::working) {
      front.jobs_ready.notify_one();
      return MHD_YES;
    }
    ++front.busy_refusals;
    x.step = Step::answer;
    HttpResponse busy = json_refusal(503, "the appliance is busy; try again in a second");
    busy.set_header("Retry-After", "1");
    return queue_response(front, connection, busy, nullptr);
  }
  if (x.step != Step::answer) return MHD_YES;
  if (x.response.stream) {
    const MHD_ConnectionInfo* info = MHD_get_connection_info(connection, MHD_CONNECTION_INFO_CONNECTION_FD);
    x.fd = info ? info->connect_fd : -1;
    std::weak_ptr<Exchange> weak = *holder;
    x.response.stream->on_ready([weak] {
      if (auto s = weak.lock()) wake(*s);
    });
    std::lock_guard lock(front.watch_mutex);
    front.streams.push_back(weak);
  }
  return queue_response(front, connection, x.response, &x);
}

void on_completed(void* cls, MHD_Connection* connection, void** con_cls, MHD_RequestTerminationCode) {
  Impl& front = *static_cast<Impl*>(cls);
  mark_request_done(front, connection, false);  // the next request on this connection has its own deadline
  auto* holder = static_cast<std::shared_ptr<Exchange>*>(*con_cls);
  if (!holder) return;
  std::shared_ptr<ResponseStream> stream;
  {
    std::lock_guard lock((*holder)->mutex);
    (*holder)->completed = true;
    stream = (*holder)->response.stream;
  }
  if (stream) stream->closed();
  delete holder;
  *con_cls = nullptr;
}

void on_connection(void* cls, MHD_Connection* connection, void** socket_context, MHD_ConnectionNotificationCode code) {
  Impl& front = *static_cast<Impl*>(cls);
  if (code == MHD_CONNECTION_NOTIFY_STARTED) {
    auto* w = new SocketWatch;
    const MHD_ConnectionInfo* info = MHD_get_connection_info(connection, MHD_CONNECTION_INFO_CONNECTION_FD);
    w->fd = info ? dup(info->connect_fd) : -1;
    w->request_since = seconds_now();
    std::lock_guard lock(front.watch_mutex);
    front.sockets.insert(w);
    *socket_context = w;
  } else if (code == MHD_CONNECTION_NOTIFY_CLOSED) {
    auto* w = static_cast<SocketWatch*>(*socket_context);
    if (!w) return;
    std::lock_guard lock(front.watch_mutex);
    front.sockets.erase(w);
    if (w->fd >= 0) close(w->fd);
    delete w;
    *socket_context = nullptr;
  }
}

void log_from_library(void*, const char* format, va_list args) {
  char text[512];
  std::vsnprintf(text, sizeof text, format, args);
  std::string line(text);
  while (!line.empty() && (line.back() == '\n' || line.back() == '\r')) line.pop_back();
  logger().debug("libmicrohttpd: {}", line);
}

void work(Impl& front) {
  for (;;) {
    std::shared_ptr<Exchange> x;
    {
      std::unique_lock lock(front.jobs_mutex);
      front.jobs_ready.wait(lock, [&] { return !front.jobs.empty() || front.workers_stopping; });
      if (front.jobs.empty()) return;
      x = std::move(front.jobs.front());
      front.jobs.pop_front();
    }
    try {
      front.handler(x->request, x->response);
    } catch (const std::exception& e) {
      logger().error("{} {}: {}", x->request.method, x->request.path, e.what());
      x->response = json_refusal(500, std::string("internal error: ") + e.what());
    } catch (...) {
      logger().error("{} {}: an exception that is not a std::exception", x->request.method, x->request.path);
      x->response = json_refusal(500, "internal error");
    }
    {
      std::lock_guard lock(x->mutex);
      x->step = Step::answer;
    }
    MHD_resume_connection(x->connection);
  }
}

// Five times a second: cuts requests past their deadline, ends streams whose client has hung
// up, and once a second lets every waiting stream look again (keep-alives, a session's end).
void tick(Impl& front) {
  double last_round = 0;
  while (!front.stopping) {
    {
      std::unique_lock lock(front.ticker_mutex);
      front.ticker_wake.wait_for(lock, std::chrono::milliseconds(200), [&] { return front.stopping.load(); });
    }
    const double now = seconds_now();
    std::vector<std::shared_ptr<Exchange>> streams;
    uint64_t cut = 0;
    {
      std::lock_guard lock(front.watch_mutex);
      for (SocketWatch* w : front.sockets) {
        if (w->request_done || w->cut || w->fd < 0 || now - w->request_since <= front.options.request_deadline_s) continue;
        ++front.heads_cut;  // counted before the client can see its connection end
        shutdown(w->fd, SHUT_RDWR);
        w->cut = true;
        ++cut;
      }
      std::erase_if(front.streams, [](const std::weak_ptr<Exchange>& s) { return s.expired(); });
      for (const auto& weak : front.streams) {
        if (auto s = weak.lock()) streams.push_back(std::move(s));
      }
    }
    if (cut > 0) {
      logger().warn("web: closed {} connection(s) whose request took over {:.0f} s to arrive", cut, front.options.request_deadline_s);
    }
    const bool round = now - last_round >= 1.0;
    if (round) last_round = now;
    for (const auto& s : streams) {
      bool gone = false;
      {
        std::lock_guard lock(s->mutex);
        if (s->suspended && !s->completed && s->fd >= 0) {
          pollfd p{s->fd, POLLRDHUP, 0};
          gone = poll(&p, 1, 0) > 0 && (p.revents & (POLLRDHUP | POLLHUP | POLLERR)) != 0;
          if (gone) s->client_gone = true;
        }
      }
      if (gone) ++front.streams_hung_up;
      if (gone || round) wake(*s);
    }
  }
}

bool parse_address(const std::string& text, int port, sockaddr_storage& address, bool& ipv6) {
  std::memset(&address, 0, sizeof address);
  auto* v4 = reinterpret_cast<sockaddr_in*>(&address);
  if (inet_pton(AF_INET, text.c_str(), &v4->sin_addr) == 1) {
    v4->sin_family = AF_INET;
    v4->sin_port = htons(static_cast<uint16_t>(port));
    ipv6 = false;
    return true;
  }
  auto* v6 = reinterpret_cast<sockaddr_in6*>(&address);
  if (inet_pton(AF_INET6, text.c_str(), &v6->sin6_addr) == 1) {
    v6->sin6_family = AF_INET6;
    v6->sin6_port = htons(static_cast<uint16_t>(port));
    ipv6 = true;
    return true;
  }
  return false;
}

}  // namespace

HttpFront::HttpFront(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
HttpFront::~HttpFront() { stop(); }
int HttpFront::port() const { return impl_->port; }

HttpFrontStats HttpFront::stats() const {
  HttpFrontStats s{impl_->heads_cut.load(), impl_->busy_refusals.load(), impl_->streams_hung_up.load(), 0};
  std::lock_guard lock(impl_->jobs_mutex);
  s.waiting = impl_->jobs.size();
  return s;
}

Result<std::unique_ptr<HttpFront>> HttpFront::start(const HttpFrontOptions& options, HeadCheck check, Handler handler) {
  auto impl = std::make_unique<Impl>();
  impl->options = options;
  impl->check = std::move(check);
  impl->handler = std::move(handler);
  sockaddr_storage address{};
  bool ipv6 = false;
  if (!parse_address(options.bind, options.port, address, ipv6)) {
    return make_error(fmt::format("web: cannot listen on '{}': not an IPv4 or IPv6 address", options.bind));
  }
  const bool tls = !options.tls_certificate_pem.empty();
  if (tls != !options.tls_key_pem.empty()) return make_error("web: TLS needs both a certificate and its key");
  unsigned flags = MHD_USE_INTERNAL_POLLING_THREAD | MHD_USE_EPOLL | MHD_ALLOW_SUSPEND_RESUME | MHD_USE_ERROR_LOG;
  if (ipv6) flags |= MHD_USE_IPv6;
  if (tls) flags |= MHD_USE_TLS;
  Impl* raw = impl.get();
  std::vector<MHD_OptionItem> items = {
      {MHD_OPTION_SOCK_ADDR, 0, &address},
      {MHD_OPTION_CONNECTION_LIMIT, static_cast<intptr_t>(options.max_connections), nullptr},
      {MHD_OPTION_PER_IP_CONNECTION_LIMIT, static_cast<intptr_t>(options.max_connections_per_address), nullptr},
      {MHD_OPTION_CONNECTION_TIMEOUT, static_cast<intptr_t>(options.idle_timeout_s), nullptr},
      {MHD_OPTION_CONNECTION_MEMORY_LIMIT, static_cast<intptr_t>(options.connection_memory_bytes), nullptr},
      {MHD_OPTION_NOTIFY_COMPLETED, reinterpret_cast<intptr_t>(&on_completed), raw},
      {MHD_OPTION_NOTIFY_CONNECTION, reinterpret_cast<intptr_t>(&on_connection), raw},
      {MHD_OPTION_EXTERNAL_LOGGER, reinterpret_cast<intptr_t>(&log_from_library), nullptr},
      {MHD_OPTION_STRICT_FOR_CLIENT, 1, nullptr},
      {MHD_OPTION_LISTENING_ADDRESS_REUSE, 1, nullptr},
  };
  if (tls) {
    items.push_back({MHD_OPTION_HTTPS_MEM_KEY, 0, const_cast<char*>(impl->options.tls_key_pem.c_str())});
    items.push_back({MHD_OPTION_HTTPS_MEM_CERT, 0, const_cast<char*>(impl->options.tls_certificate_pem.c_str())});
  }
  items.push_back({MHD_OPTION_END, 0, nullptr});
  // The port is in the address (MHD_OPTION_SOCK_ADDR); the argument is ignored then.
  impl->daemon = MHD_start_daemon(flags, static_cast<uint16_t>(options.port), nullptr, nullptr, &on_request, raw, MHD_OPTION_ARRAY, items.data(),
                                  MHD_OPTION_END);
  if (!impl->daemon) {
    return make_error(fmt::format("web: cannot listen on {}:{} (in use, or not an address of this machine?)", options.bind, options.port));
  }
  const MHD_DaemonInfo* info = MHD_get_daemon_info(impl->daemon, MHD_DAEMON_INFO_BIND_PORT);
  impl->port = info ? info->port : options.port;
  for (int i = 0; i < std::max(1, options.worker_threads); ++i) impl->workers.emplace_back([raw] { work(*raw); });
  impl->ticker = std::thread([raw] { tick(*raw); });
  return std::unique_ptr<HttpFront>(new HttpFront(std::move(impl)));
}

void HttpFront::stop() {
  if (!impl_ || impl_->stopped) return;
  Impl& front = *impl_;
  front.stopped = true;
  front.listen_socket = MHD_quiesce_daemon(front.daemon);
  {
    std::lock_guard lock(front.jobs_mutex);
    front.workers_stopping = true;
  }
  front.jobs_ready.notify_all();
  for (auto& t : front.workers) t.join();  // what was queued has run and resumed its connection
  front.stopping = true;
  front.ticker_wake.notify_all();
  front.ticker.join();
  // libmicrohttpd must not stop with a connection suspended: every stream ends now.
  for (int round = 0; round < 100; ++round) {
    std::vector<std::shared_ptr<Exchange>> streams;
    {
      std::lock_guard lock(front.watch_mutex);
      for (const auto& weak : front.streams) {
        if (auto s = weak.lock()) streams.push_back(std::move(s));
      }
    }
    bool waiting = false;
    for (const auto& s : streams) {
      wake(*s);
      std::lock_guard lock(s->mutex);
      waiting = waiting || !s->completed;
    }
    if (!waiting) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  MHD_stop_daemon(front.daemon);
  if (front.listen_socket != MHD_INVALID_SOCKET) close(front.listen_socket);
}

}  // namespace touchshell::web
