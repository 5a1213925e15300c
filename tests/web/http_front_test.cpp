// The HTTP front alone, with small handlers of the test's own, over real sockets on
// loopback: what reaches a handler, and the limits that keep a slow or greedy client from
// holding the box (docs/api.md, "Security").
#include "touchshell/web/http_front.h"

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <httplib.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <thread>

#include "raw_client.h"

namespace touchshell::web {
namespace {

using namespace std::chrono_literals;
using testing::RawClient;

HttpFrontOptions test_options() {
  HttpFrontOptions o;
  o.port = 0;
  o.worker_threads = 2;
  o.default_headers = {{"X-Content-Type-Options", "nosniff"}};
  return o;
}

std::unique_ptr<HttpFront> start(const HttpFrontOptions& options, HttpFront::Handler handler, HttpFront::HeadCheck check = nullptr) {
  auto front = HttpFront::start(options, std::move(check), std::move(handler));
  if (!front) throw std::runtime_error(front.error().message);
  return std::move(*front);
}

void answer_ok(const HttpRequest&, HttpResponse& response) { response.set_content("ok", "text/plain"); }

TEST(HttpFront, AHandlerGetsTheWholeRequestAndItsReplyGoesOutWithTheDefaultHeaders) {
  HttpRequest seen;
  auto front = start(test_options(), [&](const HttpRequest& request, HttpResponse& response) {
    seen = request;
    response.status = 201;
    response.set_header("X-Answer", "yes");
    response.set_content("made", "text/plain");
  });
  httplib::Client client("127.0.0.1", front->port());
  auto r = client.Post("/api/things?format=csv&n=2", {{"X-Trace", "abc"}}, R"({"a": 1})", "application/json");
  ASSERT_TRUE(r) << httplib::to_string(r.error());
  EXPECT_EQ(r->status, 201);
  EXPECT_EQ(r->body, "made");
  EXPECT_EQ(r->get_header_value("X-Answer"), "yes");
  EXPECT_EQ(r->get_header_value("X-Content-Type-Options"), "nosniff");
  EXPECT_EQ(seen.method, "POST");
  EXPECT_EQ(seen.path, "/api/things");
  EXPECT_EQ(seen.param("format"), "csv");
  EXPECT_EQ(seen.param("n"), "2");
  EXPECT_FALSE(seen.has_param("missing"));
  EXPECT_EQ(seen.header("x-trace"), "abc") << "header names are case-insensitive";
  EXPECT_EQ(seen.body, R"({"a": 1})");
  EXPECT_EQ(seen.remote_addr, "127.0.0.1");
}

TEST(HttpFront, TheHeadCheckRefusesBeforeTheBodyIsRead) {
  std::atomic<int> handled{0};
  auto front = start(
      test_options(), [&](const HttpRequest&, HttpResponse&) { ++handled; },
      [](const HttpRequest& head, HttpResponse& response) {
        if (head.header("Host").rfind("127.0.0.1", 0) == 0) return true;
        response.status = 421;
        response.set_content("not this box", "text/plain");
        return false;
      });
  RawClient c(front->port(), "127.0.0.1");
  ASSERT_TRUE(c.send_text("GET / HTTP/1.1\r\nHost: evil.example\r\n\r\n"));
  const std::string reply = c.receive(5s);
  EXPECT_EQ(reply.rfind("HTTP/1.1 421", 0), 0u) << reply;
  EXPECT_EQ(handled, 0);
}

TEST(HttpFront, ADeclaredBodyOverTheLimitIs413WithoutReadingIt) {
  auto options = test_options();
  options.max_body_bytes = 1000;
  auto front = start(options, answer_ok);
  RawClient c(front->port(), "127.0.0.1");
  ASSERT_TRUE(c.send_text("POST / HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Length: 5000000\r\n\r\n"));
  const std::string reply = c.receive(5s);
  EXPECT_EQ(reply.rfind("HTTP/1.1 413", 0), 0u) << reply;
}

TEST(HttpFront, ARequestThatTakesLongerThanTheDeadlineIsCut) {
  auto options = test_options();
  options.request_deadline_s = 1;
  auto front = start(options, answer_ok);
  RawClient slow(front->port(), "127.0.0.2");
  ASSERT_TRUE(slow.send_text("GET / HTTP/1.1\r\nHost: 127.0.0.1\r\n"));
  // A header line every 300 ms keeps the idle timeout away, but not the deadline.
  const auto started = std::chrono::steady_clock::now();
  for (int i = 0; i < 30 && !slow.closed(); ++i) {
    slow.send_text("X-Slow: " + std::to_string(i) + "\r\n");
    slow.receive(300ms);
  }
  EXPECT_TRUE(slow.closed()) << "still open after 9 s of a trickled head";
  EXPECT_LT(std::chrono::steady_clock::now() - started, 5s);
  EXPECT_EQ(front->stats().heads_cut, 1u);
}

TEST(HttpFront, SlowHeadsHoldNoThreadAndEachAddressHasItsCap) {
  auto options = test_options();
  options.worker_threads = 1;
  options.max_connections_per_address = 4;
  auto front = start(options, answer_ok);
  // 40 slow heads from ten addresses, four each: all held, none answered.
  std::vector<std::unique_ptr<RawClient>> slow;
  for (int i = 0; i < 40; ++i) {
    slow.push_back(std::make_unique<RawClient>(front->port(), "127.0.1." + std::to_string(1 + i % 10)));
    ASSERT_TRUE(slow.back()->connected());
    slow.back()->send_text("GET / HTTP/1.1\r\nHost: 127.0.0.1\r\n");
  }
  // A fifth from one of those addresses is closed at once.
  RawClient fifth(front->port(), "127.0.1.1");
  fifth.receive(2s);
  EXPECT_TRUE(fifth.closed());
  // Anybody else is answered, by the front's one worker.
  httplib::Client client("127.0.0.1", front->port());
  client.set_read_timeout(5, 0);
  auto r = client.Get("/");
  ASSERT_TRUE(r) << httplib::to_string(r.error());
  EXPECT_EQ(r->body, "ok");
  for (const auto& s : slow) EXPECT_FALSE(s->closed_by_peer()) << "a slow head within its deadline stays open";
}

TEST(HttpFront, AHeadLargerThanTheConnectionsMemoryIsRefusedAsItIsRead) {
  auto front = start(test_options(), answer_ok);
  RawClient flood(front->port(), "127.0.0.3");
  flood.send_text("GET / HTTP/1.1\r\nHost: 127.0.0.1\r\n");
  std::string headers;
  for (int i = 0; i < 10000; ++i) headers += "X-H" + std::to_string(i) + ": v\r\n";  // 110 kB, three times the limit
  flood.send_text(headers);  // the front may close before all of it is sent
  const std::string reply = flood.receive(5s);
  EXPECT_TRUE(reply.rfind("HTTP/1.1 431", 0) == 0 || flood.closed()) << reply;
  httplib::Client client("127.0.0.1", front->port());
  auto r = client.Get("/");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->body, "ok");
}

TEST(HttpFront, AFullQueueIs503WithRetryAfter) {
  auto options = test_options();
  options.worker_threads = 1;
  options.max_waiting = 1;
  std::mutex mutex;
  std::condition_variable released;
  bool release = false;
  std::atomic<int> started{0};
  auto front = start(options, [&](const HttpRequest&, HttpResponse& response) {
    ++started;
    std::unique_lock lock(mutex);
    released.wait(lock, [&] { return release; });
    response.set_content("done", "text/plain");
  });
  RawClient busy(front->port(), "127.0.0.4"), waiting(front->port(), "127.0.0.5"), refused(front->port(), "127.0.0.6");
  busy.send_text("GET / HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n");
  for (int i = 0; i < 200 && started == 0; ++i) std::this_thread::sleep_for(10ms);
  ASSERT_EQ(started, 1);
  waiting.send_text("GET / HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n");
  for (int i = 0; i < 500 && front->stats().waiting == 0; ++i) std::this_thread::sleep_for(10ms);
  ASSERT_EQ(front->stats().waiting, 1u);
  refused.send_text("GET / HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n");
  const std::string reply = refused.receive(5s);
  EXPECT_EQ(reply.rfind("HTTP/1.1 503", 0), 0u) << reply;
  EXPECT_NE(reply.find("Retry-After: 1"), std::string::npos) << reply;
  {
    std::lock_guard lock(mutex);
    release = true;
  }
  released.notify_all();
  EXPECT_NE(busy.receive(5s).find("done"), std::string::npos);
  EXPECT_NE(waiting.receive(5s).find("done"), std::string::npos);
  EXPECT_EQ(front->stats().busy_refusals, 1u);
}

// A stream of the test's own: pieces pushed from the test's thread.
class PushedStream : public ResponseStream {
 public:
  void push(const std::string& piece) {
    std::function<void()> wake;
    {
      std::lock_guard lock(mutex_);
      queue_ += piece;
      wake = wake_;
    }
    if (wake) wake();
  }
  bool pull(std::string& out) override {
    std::lock_guard lock(mutex_);
    out += queue_;
    queue_.clear();
    return true;
  }
  void on_ready(std::function<void()> wake) override {
    std::lock_guard lock(mutex_);
    wake_ = std::move(wake);
  }
  void closed() override { ++closed_; }
  std::atomic<int> closed_{0};

 private:
  std::mutex mutex_;
  std::string queue_;
  std::function<void()> wake_;
};

TEST(HttpFront, AStreamSendsWhatIsPushedAndEndsWhenItsClientHangsUp) {
  auto stream = std::make_shared<PushedStream>();
  auto front = start(test_options(), [&](const HttpRequest&, HttpResponse& response) { response.set_stream(stream, "text/event-stream"); });
  {
    RawClient c(front->port(), "127.0.0.7");
    c.send_text("GET /events HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n");
    std::string got = c.receive(3s);  // a stream's head: receive() waits the whole time
    EXPECT_EQ(got.rfind("HTTP/1.1 200", 0), 0u) << got;
    stream->push("event: one\n\n");
    got += c.receive(3s);
    EXPECT_NE(got.find("event: one"), std::string::npos) << got;
  }
  // The client has gone: the front sees it while the stream waits, not at its next write.
  for (int i = 0; i < 200 && stream->closed_ == 0; ++i) std::this_thread::sleep_for(10ms);
  EXPECT_EQ(stream->closed_, 1);
  EXPECT_EQ(front->stats().streams_hung_up, 1u);
}

TEST(HttpFront, StopsWithAStreamWaiting) {
  auto stream = std::make_shared<PushedStream>();
  std::atomic<bool> handled{false};
  auto front = start(test_options(), [&](const HttpRequest&, HttpResponse& response) {
    response.set_stream(stream, "text/event-stream");
    handled = true;
  });
  RawClient c(front->port(), "127.0.0.8");
  c.send_text("GET /events HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n");
  for (int i = 0; i < 500 && !handled; ++i) std::this_thread::sleep_for(10ms);
  ASSERT_TRUE(handled);
  c.receive(500ms);
  front->stop();
  EXPECT_EQ(stream->closed_, 1);
}

TEST(HttpFront, AnAddressThatIsNotOneIsNamed) {
  auto options = test_options();
  options.bind = "not-an-address";
  auto front = HttpFront::start(options, nullptr, answer_ok);
  ASSERT_FALSE(front);
  EXPECT_NE(front.error().message.find("not-an-address"), std::string::npos);
}

}  // namespace
}  // namespace touchshell::web
