// The API of docs/api.md over real HTTP on loopback, against touchshelld on the sim board:
// every route, and for each kind of bad input the right 4xx with nothing changed.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <httplib.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <functional>
#include <mutex>
#include <nlohmann/json.hpp>
#include <regex>
#include <thread>

#include "test_support.h"
#include "touchshell/store/store.h"

namespace touchshell {
namespace {

using nlohmann::json;
using namespace std::chrono_literals;

struct Reply {
  int status = 0;
  std::string body;
  httplib::Headers headers;
  json j() const { return json::parse(body, nullptr, false); }
  std::string header(const std::string& name) const {
    auto it = headers.find(name);
    return it == headers.end() ? "" : it->second;
  }
};

// touchshelld on the sim board with a store of its own, on a free port, and a browser-like
// client that keeps the session cookie and the CSRF token.
class Appliance {
 public:
  // `environment`: NAME=VALUE for the daemon (its test hooks).
  // `state`: the store's folder (another appliance's, to boot again on it); empty: a new one.
  explicit Appliance(bool first_boot_calibration, const std::string& environment = "", const std::filesystem::path& state = {},
                     const std::vector<std::string>& extra_args = {}) {
    state_ = state.empty() ? dir_ / "state" : state;
    std::vector<std::string> argv = {TOUCHSHELLD_PATH, "--board", (testing::source_dir() / "board/sim").string(), "--state-dir", state_.string(),
                                     "--first-boot-calibration", first_boot_calibration ? "true" : "false", "--web-port", "0"};
    argv.insert(argv.end(), extra_args.begin(), extra_args.end());
    if (!environment.empty()) argv.insert(argv.begin(), {"/usr/bin/env", environment});
    daemon_ = std::make_unique<testing::BackgroundProgram>(argv, dir_ / "daemon.log");
    const std::string marker = "web panel: http://127.0.0.1:";
    if (!daemon_->wait_for_log(marker, 60s)) throw std::runtime_error("the daemon did not start its web server:\n" + daemon_->log());
    const std::string log = daemon_->log();
    port_ = std::stoi(log.substr(log.find(marker) + marker.size()));
  }
  int port() const { return port_; }
  const std::filesystem::path& state() const { return state_; }
  testing::BackgroundProgram& daemon() { return *daemon_; }

  Reply call(const std::string& method, const std::string& path, const std::string& body = "", bool with_csrf = true,
             const std::string& content_type = "application/json") {
    httplib::Client client("127.0.0.1", port_);
    client.set_read_timeout(30, 0);
    httplib::Headers headers;
    if (!cookie_.empty()) headers.emplace("Cookie", cookie_);
    if (with_csrf && !csrf_.empty()) headers.emplace("X-CSRF-Token", csrf_);
    httplib::Result r = method == "GET"      ? client.Get(path, headers)
                        : method == "POST"   ? client.Post(path, headers, body, content_type)
                        : method == "PUT"    ? client.Put(path, headers, body, content_type)
                        : method == "DELETE" ? client.Delete(path, headers, body, content_type)
                                             : client.Patch(path, headers, body, content_type);
    if (!r) return {0, "no reply: " + httplib::to_string(r.error()), {}};
    Reply reply{r->status, r->body, r->headers};
    const std::string set_cookie = reply.header("Set-Cookie");
    if (!set_cookie.empty()) {
      const std::string pair = set_cookie.substr(0, set_cookie.find(';'));
      cookie_ = pair.substr(pair.find('=') + 1).empty() ? "" : pair;
    }
    if (reply.status == 200 && reply.j().is_object() && reply.j().contains("csrf")) csrf_ = reply.j()["csrf"];
    return reply;
  }
  void forget_session() {
    cookie_.clear();
    csrf_.clear();
  }
  std::string csrf() const { return csrf_; }
  std::string cookie() const { return cookie_; }
  void set_csrf(std::string token) { csrf_ = std::move(token); }
  void set_cookie(std::string cookie) { cookie_ = std::move(cookie); }

  json status() { return call("GET", "/api/status").j(); }
  // Polls the status until `pred` holds; fails with the last status otherwise.
  json wait_status(const std::function<bool(const json&)>& pred, std::chrono::seconds timeout, const std::string& what) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    json s;
    while (std::chrono::steady_clock::now() < deadline) {
      s = status();
      if (pred(s)) return s;
      std::this_thread::sleep_for(200ms);
    }
    ADD_FAILURE() << "timed out waiting for " << what << "; last status: " << s.dump() << "\n" << daemon_->log();
    return s;
  }

 private:
  testing::TempDir dir_;
  std::filesystem::path state_;
  std::unique_ptr<testing::BackgroundProgram> daemon_;
  int port_ = 0;
  std::string cookie_, csrf_;
};

// The live event stream, read on a thread of its own.
class EventListener {
 public:
  EventListener(int port, std::string cookie) : thread_([this, port, cookie] {
      httplib::Client client("127.0.0.1", port);
      client.set_read_timeout(60, 0);
      client.Get("/api/events", {{"Cookie", cookie}}, [this](const char* data, size_t size) {
        std::lock_guard lock(mutex_);
        text_.append(data, size);
        return !stop_;
      });
    }) {}
  ~EventListener() {
    stop_ = true;
    thread_.join();
  }
  std::string text() {
    std::lock_guard lock(mutex_);
    return text_;
  }
  bool wait_for(const std::string& needle, std::chrono::seconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      if (text().find(needle) != std::string::npos) return true;
      std::this_thread::sleep_for(50ms);
    }
    return false;
  }

 private:
  std::mutex mutex_;
  std::string text_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

// A TCP connection to the daemon that sends bytes as they are (what no well-behaved client
// would send); closed on destruction.
class RawConnection {
 public:
  // `from`: the loopback address to connect from (the server caps connections per address).
  RawConnection(int port, const std::string& bytes, const char* from = "127.0.0.1") : fd_(::socket(AF_INET, SOCK_STREAM, 0)) {
    if (fd_ < 0) return;
    timeval timeout{10, 0};
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof(timeout));
    sockaddr_in local{};
    local.sin_family = AF_INET;
    inet_pton(AF_INET, from, &local.sin_addr);
    ::bind(fd_, reinterpret_cast<const sockaddr*>(&local), sizeof(local));
    sockaddr_in address{};
    address.sin_family = AF_INET;
    address.sin_port = htons(static_cast<uint16_t>(port));
    address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    sent_ = ::connect(fd_, reinterpret_cast<const sockaddr*>(&address), sizeof(address)) == 0 &&
            ::send(fd_, bytes.data(), bytes.size(), MSG_NOSIGNAL) == static_cast<ssize_t>(bytes.size());
  }
  ~RawConnection() {
    if (fd_ >= 0) ::close(fd_);
  }
  RawConnection(const RawConnection&) = delete;
  RawConnection& operator=(const RawConnection&) = delete;
  // What came until `enough` holds of it, the server closed, or 10 s passed.
  std::string read(const std::function<bool(const std::string&)>& enough = [](const std::string&) { return false; }) {
    std::string reply;
    char buffer[4096];
    for (ssize_t n; sent_ && !enough(reply) && (n = ::recv(fd_, buffer, sizeof(buffer), 0)) > 0;) reply.append(buffer, static_cast<size_t>(n));
    return reply;
  }

 private:
  int fd_;
  bool sent_ = false;
};

// Sends `bytes` and returns all the reply until the server closes the connection.
std::string raw_exchange(int port, const std::string& bytes) { return RawConnection(port, bytes).read(); }

// An event stream's reply head ("HTTP/1.1 200 ..." or the refusal), read on a connection
// that stays open.
std::string stream_head(RawConnection& c) {
  return c.read([](const std::string& r) { return r.find("\r\n\r\n") != std::string::npos; }).substr(0, 12);
}

std::string concrete(const std::string& pattern) {
  std::string p = std::regex_replace(pattern, std::regex("\\{id\\}"), "1");
  p = std::regex_replace(p, std::regex("\\{index\\}"), "0");
  return std::regex_replace(p, std::regex("\\{name\\}"), "x.png");
}

TEST(Api, BadInputGetsTheRight4xxAndChangesNothing) {
  Appliance a(false);  // "calibration needed": no calibration, none made at boot
  // First boot: no password yet.
  EXPECT_EQ(a.call("GET", "/api/setup").j()["password_set"], false);
  EXPECT_EQ(a.call("GET", "/api/status").status, 401);  // a missing session
  EXPECT_EQ(a.call("POST", "/api/login", R"({"password": "whatever1"})").status, 409);
  // A bad first password: nothing stored.
  auto r = a.call("POST", "/api/setup", R"({"password": "short"})");
  EXPECT_EQ(r.status, 422);
  EXPECT_EQ(r.j()["field"], "password");
  EXPECT_EQ(a.call("POST", "/api/setup", R"({"password": )").status, 400);
  EXPECT_EQ(a.call("POST", "/api/setup", "password=correct+horse", true, "application/x-www-form-urlencoded").status, 415);
  EXPECT_EQ(a.call("POST", "/api/setup", R"({"password": 12345678})").status, 422);
  EXPECT_EQ(a.call("POST", "/api/setup", R"({"password": "correct horse", "admin": true})").status, 422);
  EXPECT_EQ(a.call("GET", "/api/setup").j()["password_set"], false);
  // The first password, and with it a session.
  r = a.call("POST", "/api/setup", R"({"password": "correct horse"})");
  ASSERT_EQ(r.status, 200) << r.body;
  EXPECT_NE(r.header("Set-Cookie").find("HttpOnly"), std::string::npos);
  EXPECT_NE(r.header("Set-Cookie").find("SameSite=Strict"), std::string::npos);
  EXPECT_EQ(a.call("POST", "/api/setup", R"({"password": "another one"})").status, 409);
  EXPECT_EQ(a.call("GET", "/api/session").j()["logged_in"], true);

  // Every route: without a session, 401; each known path with a wrong method, 405 with Allow.
  const json routes = a.call("GET", "/api/routes").j();
  ASSERT_GE(routes.size(), 30u) << routes.dump();
  const std::string csrf = a.csrf();
  for (const auto& route : routes) {
    const std::string method = route["method"], path = concrete(route["path"]);
    if (route["login"]) {
      a.forget_session();
      EXPECT_EQ(a.call(method, path, "{}").status, 401) << method << " " << path;
    }
  }
  r = a.call("POST", "/api/login", R"({"password": "correct horse"})");
  ASSERT_EQ(r.status, 200);
  for (const auto& [path, wrong] : std::vector<std::pair<std::string, std::string>>{
           {"/api/status", "DELETE"}, {"/api/logout", "GET"}, {"/api/findings", "PATCH"}, {"/api/settings", "POST"}, {"/api/events", "PUT"}, {"/api/setup", "DELETE"}}) {
    r = a.call(wrong, path, "{}");
    EXPECT_EQ(r.status, 405) << wrong << " " << path;
    EXPECT_FALSE(r.header("Allow").empty()) << wrong << " " << path;
  }
  EXPECT_EQ(a.call("GET", "/api/nothing-here").status, 404);

  // A change without the CSRF token, or with a wrong one: 403, and nothing changed.
  const json settings = a.call("GET", "/api/settings").j()["values"];
  EXPECT_EQ(a.call("PUT", "/api/settings", R"({"preview_fps": 2})", false).status, 403);
  a.set_csrf(std::string(64, '0'));
  EXPECT_EQ(a.call("PUT", "/api/settings", R"({"preview_fps": 2})").status, 403);
  a.set_csrf(csrf);
  r = a.call("PUT", "/api/settings", R"({"preview_fps": 2})");
  EXPECT_EQ(r.status, 403) << "the token of the session before this login must not work";
  a.set_csrf(a.call("GET", "/api/session").j()["csrf"]);
  EXPECT_EQ(a.call("GET", "/api/settings").j()["values"], settings);

  // Settings: malformed JSON, a wrong type, an unknown key, an oversized body: rejected whole.
  EXPECT_EQ(a.call("PUT", "/api/settings", R"({"preview_fps": )").status, 400);
  r = a.call("PUT", "/api/settings", R"({"preview_fps": 2, "jpeg_quality": "high"})");
  EXPECT_EQ(r.status, 422);
  EXPECT_EQ(r.j()["field"], "jpeg_quality");
  EXPECT_EQ(a.call("PUT", "/api/settings", R"({"preview_fps": 2, "volume": 3})").j()["field"], "volume");
  r = a.call("PUT", "/api/settings", json{{"preview_fps", 2}, {"pad", std::string(100 * 1024, 'x')}}.dump());
  EXPECT_EQ(r.status, 413);
  EXPECT_EQ(r.header("Cache-Control"), "no-store") << "httplib's own error replies too";
  // A Host that is not this box (a page elsewhere reaching it by DNS rebinding), or none:
  // refused before anything.
  const std::string rebound = raw_exchange(a.port(), "GET /api/setup HTTP/1.1\r\nHost: evil.example:" + std::to_string(a.port()) +
                                                         "\r\nConnection: close\r\n\r\n");
  EXPECT_EQ(rebound.rfind("HTTP/1.1 421", 0), 0u) << rebound;
  EXPECT_NE(rebound.find("Host 'evil.example:"), std::string::npos) << rebound;
  EXPECT_EQ(raw_exchange(a.port(), "GET /api/setup HTTP/1.0\r\n\r\n").rfind("HTTP/1.1 421", 0), 0u);
  EXPECT_EQ(raw_exchange(a.port(), "GET /api/setup HTTP/1.1\r\nConnection: close\r\n\r\n").rfind("HTTP/1.1 400", 0), 0u)
      << "HTTP/1.1 without a Host is malformed (RFC 9112), refused by the server itself";
  EXPECT_EQ(raw_exchange(a.port(), "GET /api/setup HTTP/1.1\r\nHost: localhost\r\nConnection: close\r\n\r\n").rfind("HTTP/1.1 200", 0), 0u);
  // Two Content-Lengths (two readings of where the request ends): refused before anything.
  const std::string two_lengths = raw_exchange(a.port(),
                                               "PUT /api/settings HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\n"
                                               "Content-Length: 2\r\nContent-Length: 20\r\nConnection: close\r\n\r\n{}");
  EXPECT_EQ(two_lengths.rfind("HTTP/1.1 400", 0), 0u) << two_lengths;
  EXPECT_NE(two_lengths.find("more than one Content-Length"), std::string::npos) << two_lengths;
  EXPECT_EQ(a.call("GET", "/api/settings").j()["values"], settings);
  // Out of range: clamped, and said so.
  r = a.call("PUT", "/api/settings", R"({"preview_fps": 40})");
  ASSERT_EQ(r.status, 200) << r.body;
  EXPECT_EQ(r.j()["values"]["preview_fps"], 10.0);
  EXPECT_EQ(r.j()["adjusted"][0]["key"], "preview_fps");

  // The patient's findings: checked before the state (not training here).
  EXPECT_EQ(a.call("PUT", "/api/findings", R"({"mode": "neurological",)").status, 400);
  r = a.call("PUT", "/api/findings", R"({"mode": "neurological", "facial_palsy": "two"})");
  EXPECT_EQ(r.status, 422);
  EXPECT_EQ(r.j()["field"], "facial_palsy") << r.body;
  r = a.call("PUT", "/api/findings", R"({"mode": "neurological", "facial_palsy": 7})");
  EXPECT_EQ(r.status, 422);
  EXPECT_EQ(r.j()["field"], "facial_palsy") << r.body;
  EXPECT_EQ(a.call("PUT", "/api/findings", R"({"mode": "neurological", "facial_palsy": 2})").status, 409);  // no patient runs
  EXPECT_EQ(a.status()["findings"]["mode"], "normal");
  EXPECT_EQ(a.status()["state"], "calibration_needed");
  // Other routes' inputs.
  EXPECT_EQ(a.call("POST", "/api/responses", R"({"action": "happy", "line": "pain"})").status, 422);
  EXPECT_EQ(a.call("POST", "/api/responses", R"({})").status, 422);
  EXPECT_EQ(a.call("POST", "/api/responses", R"({"action": "happy"})").status, 409);
  EXPECT_EQ(a.call("POST", "/api/accuracy", R"({"targets": 1000})").j()["field"], "targets");
  EXPECT_EQ(a.call("POST", "/api/accuracy", R"({"targets": 5})").status, 409);
  EXPECT_EQ(a.call("DELETE", "/api/accuracy").status, 409);
  EXPECT_EQ(a.call("POST", "/api/sim/finger", R"({"points": []})").j()["field"], "points");
  EXPECT_EQ(a.call("POST", "/api/sim/finger", R"({"points": [{"u": 1, "v": "x"}]})").j()["field"], "points[0].v");
  EXPECT_EQ(a.call("POST", "/api/sim/finger", R"({"points": [{"u": 1, "v": 2}]})").status, 409);
  // The password changed, given the one in use: a wrong old one or a common new one
  // changes nothing; a right one ends every other session and only the new one logs in.
  const std::string first_cookie = a.cookie();
  r = a.call("POST", "/api/password", R"({"old": "not it at all", "new": "a new one for ward 7"})");
  EXPECT_EQ(r.status, 403);
  EXPECT_EQ(r.j()["field"], "old");
  r = a.call("POST", "/api/password", R"({"old": "correct horse", "new": "password1"})");
  EXPECT_EQ(r.status, 422);
  EXPECT_EQ(r.j()["field"], "new");
  {
    httplib::Client second("127.0.0.1", a.port());
    auto login = second.Post("/api/login", R"({"password": "correct horse"})", "application/json");
    ASSERT_TRUE(login && login->status == 200);
    const std::string second_cookie = login->get_header_value("Set-Cookie").substr(0, login->get_header_value("Set-Cookie").find(';'));
    ASSERT_NE(second.Get("/api/session", {{"Cookie", second_cookie}})->body.find("\"logged_in\":true"), std::string::npos);
    r = a.call("POST", "/api/password", R"({"old": "correct horse", "new": "a new one for ward 7"})");
    ASSERT_EQ(r.status, 200) << r.body;
    EXPECT_NE(second.Get("/api/session", {{"Cookie", second_cookie}})->body.find("\"logged_in\":false"), std::string::npos)
        << "the other session ended with the old password";
  }
  EXPECT_EQ(a.cookie(), first_cookie);
  EXPECT_EQ(a.call("GET", "/api/session").j()["logged_in"], true) << "this session goes on";
  EXPECT_EQ(a.call("POST", "/api/login", R"({"password": "correct horse"})").status, 401);
  ASSERT_EQ(a.call("POST", "/api/login", R"({"password": "a new one for ward 7"})").status, 200);
  EXPECT_EQ(a.call("GET", "/api/sessions/abc/events").status, 404);
  EXPECT_EQ(a.call("GET", "/api/sessions/999/events").status, 404);
  EXPECT_EQ(a.call("GET", "/api/sessions/999/export?format=xml").status, 404);
  EXPECT_EQ(a.call("GET", "/api/calibrations/1/pictures/x.png").status, 404);
  EXPECT_EQ(a.call("GET", "/api/cameras/99/frame.jpg").status, 404);
  EXPECT_EQ(a.call("POST", "/api/calibrations/1/accept").status, 404);
  EXPECT_EQ(a.call("POST", "/api/calibrations/rollback").status, 409);
  EXPECT_EQ(a.call("GET", "/api/speech/latest.wav").status, 404);

  // Static files: the panel with the usual headers, and no way out of web/.
  r = a.call("GET", "/");
  EXPECT_EQ(r.status, 200);
  EXPECT_NE(r.header("Content-Security-Policy").find("default-src 'self'"), std::string::npos);
  EXPECT_EQ(r.header("X-Content-Type-Options"), "nosniff");
  EXPECT_EQ(r.header("X-Frame-Options"), "DENY");
  for (const char* bad : {"/../CMakeLists.txt", "/%2e%2e/CMakeLists.txt", "/..%2fCMakeLists.txt", "/.%2e/README.md", "/README.md/../../CMakeLists.txt"}) {
    r = a.call("GET", bad);
    EXPECT_EQ(r.status, 404) << bad;
    EXPECT_EQ(r.body.find("cmake_minimum_required"), std::string::npos) << bad;
  }
  EXPECT_EQ(a.call("POST", "/index.html", "{}").status, 405);

  // Logging out ends the session.
  EXPECT_EQ(a.call("POST", "/api/logout").status, 200);
  EXPECT_EQ(a.call("GET", "/api/status").status, 401);
  // Too many failed logins: 429 with Retry-After, even for the right password.
  for (int i = 0; i < 5; ++i) EXPECT_EQ(a.call("POST", "/api/login", R"({"password": "wrong password"})").status, 401) << i;
  r = a.call("POST", "/api/login", R"({"password": "correct horse"})");
  EXPECT_EQ(r.status, 429);
  EXPECT_GT(std::stoi(r.header("Retry-After").empty() ? "0" : r.header("Retry-After")), 0);

  ASSERT_TRUE(a.daemon().signal(SIGTERM));
  EXPECT_EQ(a.daemon().wait_exit(5s), 0) << a.daemon().log();
}

// Shell profiles: the board's three shells, another one mounted from the panel with its own
// (here: no) calibration, remembered at the next boot, and --shell over that.
TEST(Api, AnotherShellIsMountedFromThePanelAndRememberedAtTheNextBoot) {
  testing::TempDir keep;
  const auto state = keep / "state";
  std::string cookie, csrf;
  {
    Appliance a(false, "", state);
    ASSERT_EQ(a.call("POST", "/api/setup", R"({"password": "correct horse"})").status, 200);
    json shells = a.call("GET", "/api/shells").j();
    EXPECT_EQ(shells["mounted"], "human") << shells.dump();
    ASSERT_EQ(shells["shells"].size(), 3u) << shells.dump();
    EXPECT_EQ(shells["shells"][1]["name"], "cartoon");
    EXPECT_TRUE(shells["shells"][1]["active_calibration"].is_null());
    EXPECT_EQ(a.status()["shell"], "human");
    auto bad = a.call("PUT", "/api/shell", R"({"name": "dragon"})");
    EXPECT_EQ(bad.status, 422) << bad.body;
    EXPECT_EQ(bad.j()["field"], "name");
    EXPECT_NE(bad.body.find("human, cartoon, plane"), std::string::npos) << bad.body;
    EXPECT_EQ(a.call("PUT", "/api/shell", R"({"name": 7})").status, 422);
    EXPECT_EQ(a.call("PUT", "/api/shell", R"({"name": "cartoon"})", false).status, 403) << "a change needs the CSRF token";
    EXPECT_EQ(a.call("GET", "/api/shells").j()["mounted"], "human") << "nothing changed";
    auto mounted = a.call("PUT", "/api/shell", R"({"name": "cartoon"})");
    ASSERT_EQ(mounted.status, 200) << mounted.body;
    EXPECT_EQ(mounted.j()["mounted"], "cartoon");
    const json s = a.wait_status([](const json& st) { return st["shell"] == "cartoon" && st["state"] == "calibration_needed"; }, 60s,
                                 "the cartoon shell, uncalibrated");
    EXPECT_EQ(s["shells"].size(), 3u);
    EXPECT_NE(a.daemon().log().find("shell 'cartoon' mounted from the panel"), std::string::npos);
    EXPECT_EQ(a.call("GET", "/api/calibrations").j().size(), 0u) << "the cartoon shell's calibrations: none";
    cookie = a.cookie();
    csrf = a.csrf();
  }
  {
    // The instructor's login outlives the restart: the same cookie and CSRF token work.
    Appliance again(false, "", state);
    again.set_cookie(cookie);
    again.set_csrf(csrf);
    EXPECT_EQ(again.call("GET", "/api/session").j()["logged_in"], true) << again.daemon().log();
    EXPECT_EQ(again.call("GET", "/api/shells").j()["mounted"], "cartoon") << again.daemon().log();
    EXPECT_EQ(again.call("PUT", "/api/settings", R"({"preview_fps": 3})").status, 200) << "a change with the old CSRF token";
    EXPECT_EQ(again.call("POST", "/api/logout").status, 200);
    EXPECT_EQ(again.call("GET", "/api/shells").status, 401);
  }
  {
    Appliance flag(false, "", state, {"--shell", "plane"});
    ASSERT_EQ(flag.call("POST", "/api/login", R"({"password": "correct horse"})").status, 200);
    EXPECT_EQ(flag.call("GET", "/api/shells").j()["mounted"], "plane");
  }
}

TEST(Api, EveryRouteOnATrainingAppliance) {
  Appliance a(true);  // the first boot calibrates, then trains
  ASSERT_EQ(a.call("POST", "/api/setup", R"({"password": "correct horse"})").status, 200);
  json s = a.wait_status([](const json& st) { return st["state"] == "calibrating" || st["state"] == "training"; }, 30s, "calibrating");
  s = a.wait_status([](const json& st) { return st["state"] == "training" || st["state"] == "degraded"; }, 180s, "training");
  ASSERT_TRUE(s["state"] == "training" || s["state"] == "degraded") << s.dump();
  EXPECT_EQ(s["sim"], true);
  EXPECT_EQ(s["cameras"].size(), 4u);
  EXPECT_EQ(s["projector"]["width"], 1920);
  ASSERT_TRUE(s["calibration"].is_object()) << s.dump();
  const int64_t first_calibration = s["calibration"]["id"];
  EXPECT_EQ(s["calibration"]["metrics"]["ok"], true);

  std::string cookie;
  {
    // The listener needs the session cookie: log in once more to read it from the reply.
    httplib::Client client("127.0.0.1", a.port());
    auto login = client.Post("/api/login", R"({"password": "correct horse"})", "application/json");
    ASSERT_TRUE(login);
    const std::string set_cookie = login->get_header_value("Set-Cookie");
    cookie = set_cookie.substr(0, set_cookie.find(';'));
  }
  EventListener events(a.port(), cookie);
  ASSERT_TRUE(events.wait_for("event: state", 10s)) << events.text();
  {
    // Event streams: the 31 places beside this listener taken (from eight addresses: the
    // server takes at most 16 connections from one), the next is refused; once those clients
    // close, their places are free again at once (the front sees a waiting stream's client
    // hang up), not at a keep-alive.
    const std::string request = "GET /api/events HTTP/1.1\r\nHost: 127.0.0.1\r\nCookie: " + cookie + "\r\n\r\n";
    const std::vector<std::string> addresses = {"127.0.2.1", "127.0.2.2", "127.0.2.3", "127.0.2.4", "127.0.2.5", "127.0.2.6", "127.0.2.7", "127.0.2.8"};
    {
      std::vector<std::unique_ptr<RawConnection>> streams;
      for (int i = 0; i < 31; ++i) {
        streams.push_back(std::make_unique<RawConnection>(a.port(), request, addresses[static_cast<size_t>(i) % addresses.size()].c_str()));
        ASSERT_EQ(stream_head(*streams.back()), "HTTP/1.1 200") << "stream " << i;
      }
      RawConnection one_more(a.port(), request);
      EXPECT_EQ(stream_head(one_more), "HTTP/1.1 503");
    }
    const auto closed = std::chrono::steady_clock::now();
    std::string head;
    while (std::chrono::steady_clock::now() - closed < 2s) {
      RawConnection again(a.port(), request);
      head = stream_head(again);
      if (head == "HTTP/1.1 200") break;
      std::this_thread::sleep_for(100ms);
    }
    EXPECT_EQ(head, "HTTP/1.1 200") << "no place free 2 s after 31 streams closed";
  }

  // The patient: findings, responses, speech. The same findings sent twice are one change:
  // of three PUTs, the second changes nothing and stores no event.
  auto r = a.call("PUT", "/api/findings", R"({"mode": "neurological", "affected": "left", "facial_palsy": 1})");
  ASSERT_EQ(r.status, 200) << r.body;
  r = a.call("PUT", "/api/findings", R"({"mode": "neurological", "affected": "left", "facial_palsy": 1})");
  ASSERT_EQ(r.status, 200) << r.body;
  EXPECT_EQ(r.j()["findings"]["facial_palsy"], 1);
  r = a.call("PUT", "/api/findings", R"({"mode": "neurological", "affected": "left", "facial_palsy": 2})");
  ASSERT_EQ(r.status, 200) << r.body;
  EXPECT_EQ(r.j()["findings"]["facial_palsy"], 2);
  a.wait_status([](const json& st) { return st["findings"]["facial_palsy"] == 2; }, 5s, "the findings in the status");
  EXPECT_TRUE(events.wait_for("event: findings", 5s));
  ASSERT_TRUE(events.wait_for("\"facial_palsy\":2", 5s)) << events.text();
  EXPECT_TRUE(events.wait_for("event: mode_change", 5s));
  {
    const std::string text = events.text();
    size_t changes = 0;
    for (size_t at = text.find("event: mode_change"); at != std::string::npos; at = text.find("event: mode_change", at + 1)) ++changes;
    EXPECT_EQ(changes, 2u) << text;
  }
  const json responses = a.call("GET", "/api/responses").j();
  EXPECT_GE(responses["actions"].size(), 8u);
  EXPECT_GE(responses["lines"].size(), 6u);
  EXPECT_EQ(a.call("POST", "/api/responses", R"({"action": "happy"})").status, 202);
  EXPECT_EQ(a.call("POST", "/api/responses", R"({"action": "dance"})").j()["field"], "action");
  EXPECT_EQ(a.call("POST", "/api/responses", R"({"line": "pain"})").status, 202);
  ASSERT_TRUE(events.wait_for("My head hurts", 10s)) << events.text();
  ASSERT_TRUE(events.wait_for("event: response_finished", 20s)) << events.text();  // a busy patient would not answer the touch
  // An exam command: listed, obeyed (the event says so), an unknown one named.
  EXPECT_GE(responses["commands"].size(), 7u);
  EXPECT_EQ(a.call("POST", "/api/responses", R"({"command": "show_teeth"})").status, 202);
  EXPECT_TRUE(events.wait_for("event: command", 5s)) << events.text();
  EXPECT_TRUE(events.wait_for("\"reason\":\"obeyed\"", 5s)) << events.text();
  EXPECT_EQ(a.call("POST", "/api/responses", R"({"command": "wink"})").j()["field"], "command");
  EXPECT_EQ(a.call("POST", "/api/responses", R"({"command": "show_teeth", "line": "pain"})").status, 422);
  // The consistency of the findings: a left palsy implies a right-hemisphere lesion.
  EXPECT_EQ(a.call("GET", "/api/status").j()["consistency"]["lesion"], "right hemisphere");
  r = a.call("GET", "/api/speech/latest.wav");
  EXPECT_EQ(r.status, 200);
  EXPECT_EQ(r.header("Content-Type"), "audio/wav");
  EXPECT_EQ(r.body.substr(0, 4), "RIFF");

  // The virtual finger on the left cheek: the cameras see it, sensing finds it, the patient
  // answers (a palsy: the left side still feels; sensory is 0).
  r = a.call("POST", "/api/sim/finger", R"({"points": [{"u": 830, "v": 600, "t_s": 0}]})");
  ASSERT_EQ(r.status, 202) << r.body;
  ASSERT_TRUE(events.wait_for("\"region\":\"cheek_left\"", 15s)) << events.text();
  EXPECT_TRUE(events.wait_for("left cheek", 10s)) << events.text();

  // Pictures.
  r = a.call("GET", "/api/projector/preview.jpg");
  EXPECT_EQ(r.status, 200);
  EXPECT_EQ(r.body.substr(0, 2), "\xff\xd8");
  EXPECT_EQ(r.header("Cache-Control"), "no-store");
  r = a.call("GET", "/api/cameras/3/frame.jpg");
  EXPECT_EQ(r.status, 200);
  EXPECT_EQ(r.body.substr(0, 2), "\xff\xd8");
  EXPECT_EQ(a.call("GET", "/api/cameras/4/frame.jpg").status, 404);

  // The accuracy test: targets one at a time, the sim finger on each.
  r = a.call("POST", "/api/accuracy", R"({"targets": 4})");
  ASSERT_EQ(r.status, 202) << r.body;
  EXPECT_EQ(a.call("POST", "/api/accuracy", R"({"targets": 4})").status, 409);
  EXPECT_EQ(a.call("PUT", "/api/findings", R"({"facial_palsy": 1})").status, 409);
  a.wait_status([](const json& st) { return st["state"] == "accuracy_test"; }, 5s, "the accuracy test's state");
  json accuracy;
  for (int i = 0; i < 300; ++i) {
    accuracy = a.call("GET", "/api/accuracy").j();
    if (!accuracy["running"] && accuracy["done"] == 4) break;
    std::this_thread::sleep_for(200ms);
  }
  ASSERT_EQ(accuracy["done"], 4) << accuracy.dump();
  EXPECT_EQ(accuracy["summary"]["missed"], 0) << accuracy.dump();
  EXPECT_LT(accuracy["summary"]["mean_mm"].get<double>(), 5.0) << accuracy.dump();
  EXPECT_TRUE(accuracy["run_id"].is_number());
  EXPECT_EQ(a.call("GET", "/api/accuracy/runs").j().size(), 1u);
  EXPECT_TRUE(events.wait_for("event: accuracy_done", 5s));
  EXPECT_EQ(a.call("DELETE", "/api/accuracy").status, 409);

  // Sessions: the finger's touch is in the record, and in the export.
  const json sessions = a.call("GET", "/api/sessions").j();
  ASSERT_GE(sessions.size(), 1u);
  const std::string session = std::to_string(sessions[0]["id"].get<int64_t>());
  const json session_events = a.call("GET", "/api/sessions/" + session + "/events").j();
  bool touched_cheek = false;
  for (const auto& e : session_events) touched_cheek = touched_cheek || (e["kind"] == "touch" && e["region"] == "cheek_left");
  EXPECT_TRUE(touched_cheek) << session_events.dump();
  r = a.call("GET", "/api/sessions/" + session + "/export?format=csv");
  EXPECT_EQ(r.status, 200);
  EXPECT_EQ(r.body.rfind("time,kind,region,mode,detail\r\n", 0), 0u) << r.body.substr(0, 100);
  EXPECT_NE(r.body.find(",touch,cheek_left,neurological,"), std::string::npos) << r.body;
  EXPECT_NE(r.header("Content-Disposition").find("session-" + session + ".csv"), std::string::npos);
  EXPECT_EQ(r.header("Cache-Control"), "no-store") << "a session's record is for no cache";
  EXPECT_EQ(a.call("GET", "/api/sessions/" + session + "/export?format=json").j().size(), session_events.size());
  EXPECT_EQ(a.call("GET", "/api/sessions/" + session + "/export?format=xml").status, 422);

  // Cases: the library, a bad start named, the hypoglycaemia case at 60 times real time, its
  // note, the instructor's "Give glucose" (next), the step a minute after it; the
  // instructor's words; the trainee's NIHSS scored in the debrief and its exports.
  const json library = a.call("GET", "/api/cases").j();
  EXPECT_EQ(library["cases"].size(), 6u) << library.dump();
  EXPECT_TRUE(library["problems"].empty()) << library.dump();
  EXPECT_EQ(a.call("POST", "/api/case/pause", "{}").status, 409);
  EXPECT_EQ(a.call("POST", "/api/case/start", R"({"id": "nope"})").j()["field"], "id");
  EXPECT_EQ(a.call("POST", "/api/case/start", R"({"id": "worsening", "speed": 500})").j()["field"], "speed");
  EXPECT_EQ(a.call("POST", "/api/case/jump", "{}").status, 404);
  r = a.call("POST", "/api/case/start", R"({"id": "hypoglycaemia", "speed": 60})");
  ASSERT_EQ(r.status, 200) << r.body;
  EXPECT_EQ(r.j()["running"], true);
  EXPECT_EQ(r.j()["steps_done"], 1);
  EXPECT_NE(r.j()["notes"][0]["text"].get<std::string>().find("2.1 mmol/L"), std::string::npos) << r.body;
  EXPECT_EQ(a.call("POST", "/api/case/start", R"({"id": "worsening"})").status, 409);
  EXPECT_EQ(a.status()["findings"]["facial_palsy"], 2) << "the case's findings at its start";
  EXPECT_TRUE(events.wait_for("event: case", 5s));
  r = a.call("POST", "/api/case/pause", "{}");
  EXPECT_EQ(r.j()["paused"], true);
  const double paused_at = r.j()["clock_s"];
  std::this_thread::sleep_for(300ms);
  EXPECT_EQ(a.call("GET", "/api/case").j()["clock_s"], paused_at) << "a paused case's clock stands";
  ASSERT_EQ(a.call("POST", "/api/case/resume", "{}").status, 200);
  r = a.call("POST", "/api/case/next", "{}");  // "Give glucose"
  ASSERT_EQ(r.status, 200) << r.body;
  EXPECT_EQ(r.j()["steps_done"], 2);
  EXPECT_EQ(a.status()["findings"]["mode"], "normal");
  ASSERT_TRUE(events.wait_for("better. What happened", 10s)) << events.text();  // 60 s on the case's clock later
  EXPECT_EQ(a.call("GET", "/api/case").j()["finished"], true);
  EXPECT_EQ(a.call("POST", "/api/case/next", "{}").status, 409);
  EXPECT_EQ(a.call("POST", "/api/say", R"({"text": "  "})").j()["field"], "text");
  EXPECT_EQ(a.call("POST", "/api/say", R"({"text": "The nurse is here now."})").status, 202);
  ASSERT_TRUE(events.wait_for("The nurse is here now.", 10s)) << events.text();
  EXPECT_TRUE(events.wait_for("event: say", 5s));
  r = a.call("POST", "/api/case/end", "{}");
  ASSERT_EQ(r.status, 200) << r.body;
  EXPECT_EQ(r.j()["running"], false);
  const int64_t case_session = r.j()["last"]["session"];
  const std::string debrief = "/api/sessions/" + std::to_string(case_session);
  EXPECT_EQ(a.call("PUT", debrief + "/nihss", R"({"items": {"4": 9}})").j()["field"], "items");
  EXPECT_EQ(a.call("PUT", "/api/sessions/999/nihss", R"({"items": {}})").status, 404);
  r = a.call("PUT", debrief + "/nihss", R"({"trainee": "A. Student", "items": {"4": 0, "1a": 0}})");
  ASSERT_EQ(r.status, 200) << r.body;
  EXPECT_EQ(r.j()["case_id"], "hypoglycaemia");
  EXPECT_EQ(r.j()["trainee"], "A. Student");
  EXPECT_EQ(r.j()["score"]["expected_total"], 0) << "after glucose the patient is normal";
  EXPECT_EQ(r.j()["score"]["missed"].size(), 8u) << r.body;  // the eight items left blank
  EXPECT_EQ(a.call("GET", debrief + "/debrief").j()["score"]["entered_total"], 0);
  EXPECT_EQ(a.call("GET", debrief + "/debrief?run=0").j()["runs"].size(), 1u);  // the session's one case
  EXPECT_EQ(a.call("GET", debrief + "/debrief?run=1").status, 404);
  EXPECT_EQ(a.call("GET", debrief + "/debrief?run=x").j()["field"], "run");
  EXPECT_EQ(a.call("PUT", debrief + "/nihss", R"({"items": {}, "run": 1})").j()["field"], "run");
  r = a.call("GET", debrief + "/debrief.csv");
  EXPECT_EQ(r.body.rfind("section,id,name,expected,entered,correct_or_done,time_s\r\n", 0), 0u) << r.body.substr(0, 100);
  EXPECT_NE(r.header("Content-Disposition").find("debrief-" + std::to_string(case_session) + ".csv"), std::string::npos);
  EXPECT_EQ(r.header("Cache-Control"), "no-store");
  r = a.call("GET", debrief + "/debrief.html");
  EXPECT_EQ(r.header("Content-Type"), "text/html; charset=utf-8");
  EXPECT_NE(r.body.find("A. Student"), std::string::npos);
  EXPECT_EQ(a.call("GET", debrief + "/debrief.pdf").status, 404);
  EXPECT_EQ(a.call("DELETE", debrief).status, 409) << "the session training writes cannot be deleted";

  // Calibrations, their pictures, a recalibration with progress, accept and roll back.
  json calibrations = a.call("GET", "/api/calibrations").j();
  ASSERT_EQ(calibrations.size(), 1u);
  ASSERT_FALSE(calibrations[0]["pictures"].empty());
  r = a.call("GET", "/api/calibrations/" + std::to_string(first_calibration) + "/pictures/" + calibrations[0]["pictures"][0].get<std::string>());
  EXPECT_EQ(r.status, 200);
  EXPECT_EQ(r.body.substr(1, 3), "PNG");
  EXPECT_EQ(r.header("Cache-Control"), "no-store");
  EXPECT_EQ(a.call("GET", "/api/calibrations/" + std::to_string(first_calibration) + "/pictures/..%2F..%2Fstore.sqlite").status, 404);
  r = a.call("GET", "/api/calibration/live.jpg");
  EXPECT_EQ(r.status, 404) << "no live camera calibration has run";
  EXPECT_NE(r.body.find("no live camera calibration"), std::string::npos) << r.body;
  EXPECT_EQ(a.call("POST", "/api/calibration", R"({"live": 1})").status, 422);
  ASSERT_EQ(a.call("POST", "/api/calibration").status, 202);
  EXPECT_EQ(a.call("POST", "/api/calibration").status, 409);
  EXPECT_EQ(a.call("GET", "/api/calibration").j()["live"], false);
  EXPECT_EQ(a.call("GET", "/api/calibration").j()["running"], true);
  ASSERT_TRUE(events.wait_for("event: calibration_done", 240s)) << events.text();
  EXPECT_TRUE(events.wait_for("event: progress", 1s));
  const json progress = a.call("GET", "/api/calibration").j();
  EXPECT_EQ(progress["running"], false);
  EXPECT_EQ(progress["percent"], 100);
  EXPECT_EQ(progress["result"]["ok"], true) << progress.dump();
  const int64_t second_calibration = progress["result"]["id"];
  EXPECT_NE(second_calibration, first_calibration);
  calibrations = a.call("GET", "/api/calibrations").j();
  ASSERT_EQ(calibrations.size(), 2u);
  EXPECT_EQ(calibrations[0]["status"], "active");
  a.wait_status([](const json& st) { return st["state"] == "training" || st["state"] == "degraded"; }, 60s, "training after the recalibration");
  r = a.call("POST", "/api/calibrations/" + std::to_string(second_calibration) + "/accept");
  EXPECT_EQ(r.status, 200) << r.body;
  EXPECT_EQ(r.j()["active"], second_calibration);
  r = a.call("POST", "/api/calibrations/rollback");
  ASSERT_EQ(r.status, 200) << r.body;
  EXPECT_EQ(r.j()["active"], first_calibration);
  s = a.wait_status([&](const json& st) { return st["calibration"].is_object() && st["calibration"]["id"] == first_calibration; }, 60s,
                    "training on the calibration rolled back to");

  // The case's session ended with the recalibration's restart: now it can be deleted, with
  // its events.
  EXPECT_EQ(a.call("DELETE", debrief).status, 200);
  EXPECT_EQ(a.call("GET", debrief + "/events").status, 404);
  EXPECT_EQ(a.call("DELETE", debrief).status, 404);

  EXPECT_EQ(a.call("GET", "/api/settings").j()["schema"].size(), 4u);  // preview_fps, jpeg_quality, blend_s, idle_life

  // Stopping in the middle of an accuracy test, with an event-stream client connected: the
  // daemon exits 0 within 2 s (systemd's TimeoutStopSec=5 would kill it otherwise), and the
  // run so far is stored, marked stopped early.
  ASSERT_EQ(a.call("POST", "/api/accuracy", R"({"targets": 40})").status, 202);
  a.wait_status([](const json& st) { return st["state"] == "accuracy_test"; }, 5s, "the second accuracy test's state");
  EXPECT_EQ(a.call("POST", "/api/logout").status, 200);
  ASSERT_TRUE(a.daemon().signal(SIGTERM));
  EXPECT_EQ(a.daemon().wait_exit(2s), 0) << a.daemon().log();
  auto store = store::Store::open(a.state());
  ASSERT_TRUE(store) << store.error().message;
  auto runs = (*store)->accuracy_runs();
  ASSERT_TRUE(runs) << runs.error().message;
  ASSERT_EQ(runs->size(), 2u);
  bool stopped_early = false;
  for (const auto& run : *runs) stopped_early = stopped_early || run["results"].value("stopped_early", false);
  EXPECT_TRUE(stopped_early) << "the run the stop interrupted is stored as stopped early";
}

TEST(Api, ACameraThatStopsDeliveringDegradesTheStateSensingGoesOnAndItRecovers) {
  // Camera cam2 delivers nothing from 8 s to 20 s after training starts (a test hook that
  // drops its frames, as an unplugged camera would).
  Appliance a(true, "TOUCHSHELL_TEST_UNPLUG_CAMERA=cam2:8:20");
  ASSERT_EQ(a.call("POST", "/api/setup", R"({"password": "correct horse"})").status, 200);
  json s = a.wait_status([](const json& st) { return st["state"] == "training" || st["state"] == "degraded"; }, 180s, "training");
  s = a.wait_status([](const json& st) { return st["state"] == "degraded"; }, 30s, "the degraded state");
  ASSERT_EQ(s["state"], "degraded") << s.dump();
  EXPECT_NE(s["reason"].get<std::string>().find("camera cam2"), std::string::npos) << s.dump();
  EXPECT_EQ(s["cameras"][2]["healthy"], false) << s.dump();
  EXPECT_EQ(s["cameras"][0]["healthy"], true) << s.dump();
  // Sensing goes on with the other three: the virtual finger on the left cheek is felt.
  ASSERT_EQ(a.call("POST", "/api/sim/finger", R"({"points": [{"u": 830, "v": 600, "t_s": 0}, {"u": 830, "v": 600, "t_s": 0.5}]})").status, 202);
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  bool felt = false;
  while (!felt && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(300ms);
    const json sessions = a.call("GET", "/api/sessions").j();
    if (sessions.empty()) continue;
    for (const auto& e : a.call("GET", "/api/sessions/" + std::to_string(sessions[0]["id"].get<int64_t>()) + "/events").j()) {
      felt = felt || (e["kind"] == "touch" && e["region"] == "cheek_left");
    }
  }
  EXPECT_TRUE(felt) << "no touch sensed while cam2 was out\n" << a.daemon().log();
  EXPECT_EQ(a.status()["state"], "degraded") << "the finger should have come while cam2 was still out";
  // It comes back.
  s = a.wait_status([](const json& st) { return st["state"] == "training"; }, 30s, "training again");
  EXPECT_EQ(s["reason"], "");
  EXPECT_NE(a.daemon().log().find("every camera delivers again"), std::string::npos);
  // Stopping in training: within 2 s, as in the accuracy test (Api.EveryRoute…) and in each
  // calibration stage (Lifecycle.SigtermInEachCalibrationStage…).
  ASSERT_TRUE(a.daemon().signal(SIGTERM));
  EXPECT_EQ(a.daemon().wait_exit(2s), 0) << a.daemon().log();
}

}  // namespace
}  // namespace touchshell
