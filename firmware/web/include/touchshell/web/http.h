#pragma once
// HTTP as the API's handlers see it: a request with its whole body, and a reply that is a
// body or a stream. The front (http_front.h) reads them off the network; nothing here does
// I/O.

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace touchshell::web {

using HttpHeaders = std::vector<std::pair<std::string, std::string>>;

struct HttpRequest {
  std::string method;       // "GET", "POST", ...
  std::string path;         // decoded, without the query
  HttpHeaders headers;      // as they came, in order
  std::map<std::string, std::string> params;  // the query's arguments, decoded
  std::string body;
  std::string remote_addr;  // the client's address, without its port

  bool has_header(std::string_view name) const;  // names are case-insensitive
  std::string header(std::string_view name) const;  // the first such header, or ""
  size_t header_count(std::string_view name) const;
  bool has_param(const std::string& name) const { return params.count(name) > 0; }
  std::string param(const std::string& name) const;
};

// A reply that comes a piece at a time (the event stream), sent chunked until it ends.
// The front calls pull() on its own thread and never waits in it.
class ResponseStream {
 public:
  virtual ~ResponseStream() = default;
  // Appends what is ready to `out`; false once the stream has ended.
  virtual bool pull(std::string& out) = 0;
  // `wake` is to be called, from any thread, when pull() has something new. Set once, before
  // the first pull().
  virtual void on_ready(std::function<void()> wake) = 0;
  // The client has gone or the server is stopping; called once, after the last pull().
  virtual void closed() = 0;
};

struct HttpResponse {
  int status = 200;
  HttpHeaders headers;
  std::string body;
  std::shared_ptr<ResponseStream> stream;  // when set, the reply is this stream, not `body`

  // Replaces a header of that name (case-insensitive).
  void set_header(const std::string& name, std::string value);
  bool has_header(std::string_view name) const;
  std::string header(std::string_view name) const;
  void set_content(std::string content, const std::string& content_type);
  void set_stream(std::shared_ptr<ResponseStream> s, const std::string& content_type);
};

bool same_header_name(std::string_view a, std::string_view b);

}  // namespace touchshell::web
