// A box on the network speaks HTTPS with its own certificate (docs/api.md, "Security"):
// touchshelld on the sim board's devices with a board file that binds 0.0.0.0, over real
// TLS on loopback (Debian's cpp-httplib is built with OpenSSL: its SSLClient is the client).
#include <gtest/gtest.h>
#include <httplib.h>
#include <sys/stat.h>

#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <thread>

#include "raw_client.h"
#include "test_support.h"

namespace touchshell {
namespace {

using nlohmann::json;
using namespace std::chrono_literals;

// The sim board's file with the web on every address, its relative paths made absolute.
std::filesystem::path networked_board(const std::filesystem::path& dir, bool tls = true) {
  std::ifstream in(testing::source_dir() / "board/sim/board.json");
  json board = json::parse(in);
  board["web"] = {{"bind", "0.0.0.0"}, {"port", 8080}};
  if (!tls) board["web"]["tls"] = false;
  board["audio"]["device"] = (dir / "audio").string();
  board["storage"]["directory"] = (dir / "state").string();
  const auto file = dir / "board.json";
  std::ofstream(file) << board.dump(2);
  return file;
}

struct Started {
  std::unique_ptr<testing::BackgroundProgram> daemon;
  int port = 0;
  std::string fingerprint;  // as the log gives it
};

// `environment`: NAME=VALUE settings for the daemon (its test hooks).
Started start_daemon(const std::filesystem::path& board, const std::filesystem::path& dir, const std::string& log_name,
                     const std::string& scheme = "https", const std::vector<std::string>& environment = {}) {
  Started s;
  std::vector<std::string> argv{TOUCHSHELLD_PATH, "--board", board.string(), "--state-dir", (dir / "state").string(), "--first-boot-calibration", "false",
                                "--web-port", "0"};
  if (!environment.empty()) {
    argv.insert(argv.begin(), environment.begin(), environment.end());
    argv.insert(argv.begin(), "/usr/bin/env");
  }
  s.daemon = std::make_unique<testing::BackgroundProgram>(argv, dir / log_name);
  const std::string marker = "web panel: " + scheme + "://0.0.0.0:";
  if (!s.daemon->wait_for_log(marker, 60s)) throw std::runtime_error("no " + scheme + " web panel:\n" + s.daemon->log());
  const std::string log = s.daemon->log();
  s.port = std::stoi(log.substr(log.find(marker) + marker.size()));
  std::smatch m;
  if (std::regex_search(log, m, std::regex("fingerprint is ([0-9A-F:]{95})"))) s.fingerprint = m[1];
  return s;
}

std::string openssl_fingerprint(const std::filesystem::path& certificate) {
  const std::string command = "openssl x509 -noout -fingerprint -sha256 -in '" + certificate.string() + "'";
  FILE* p = popen(command.c_str(), "r");
  if (!p) return "";
  char line[256] = {};
  const bool read = fgets(line, sizeof line, p) != nullptr;
  pclose(p);
  const std::string text = read ? line : "";
  const auto eq = text.find('=');
  return eq == std::string::npos ? "" : text.substr(eq + 1, 95);
}

// Waits until the projector shows the setup code; the code, from the journal.
template <typename Client>
std::string shown_setup_code(Client& client, testing::BackgroundProgram& daemon, const char* pattern = "setup code ([0-9]{3} [0-9]{3})") {
  for (int i = 0; i < 300 && json::parse(client.Get("/api/setup")->body)["code_shown"] != true; ++i) std::this_thread::sleep_for(100ms);
  std::smatch code;
  const std::string log = daemon.log();
  return std::regex_search(log, code, std::regex(pattern)) ? code[1].str() : std::string();
}

TEST(Https, ABoxOnTheNetworkServesHttpsWithItsOwnCertificateAndKeepsIt) {
  testing::TempDir dir;
  const auto board = networked_board(dir.path());
  Started first = start_daemon(board, dir.path(), "first.log");
  const auto tls = dir.path() / "state/tls";
  ASSERT_TRUE(std::filesystem::exists(tls / "certificate.pem")) << first.daemon->log();
  struct stat folder {};
  ASSERT_EQ(stat(tls.c_str(), &folder), 0);
  EXPECT_EQ(folder.st_mode & 0777, 0700u) << "the key's folder is the daemon's alone";
  ASSERT_EQ(first.fingerprint.size(), 95u) << first.daemon->log();
  EXPECT_EQ(first.fingerprint, openssl_fingerprint(tls / "certificate.pem")) << "the log's fingerprint is the certificate's";

  // A client that trusts only this certificate, checking it names 127.0.0.1.
  httplib::SSLClient client("127.0.0.1", first.port);
  client.set_ca_cert_path((tls / "certificate.pem").c_str());
  client.enable_server_certificate_verification(true);
  client.set_read_timeout(30, 0);
  auto r = client.Get("/api/setup");
  ASSERT_TRUE(r) << httplib::to_string(r.error());
  EXPECT_EQ(r->status, 200);
  EXPECT_EQ(json::parse(r->body)["code_needed"], true) << "a box on the network asks for its setup code";

  // The first password needs the code the box shows on its projector and in its journal:
  // without it, or with a wrong one, nothing is set.
  const std::string code = shown_setup_code(client, *first.daemon);
  ASSERT_EQ(json::parse(client.Get("/api/setup")->body)["code_shown"], true) << "the projector shows the code once the box has booted";
  ASSERT_FALSE(code.empty()) << first.daemon->log();
  r = client.Post("/api/setup", R"({"password": "a long instructor password"})", "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 403) << r->body;
  EXPECT_EQ(json::parse(r->body)["field"], "code");
  const std::string wrong = code == "000 000" ? "000 001" : "000 000";
  r = client.Post("/api/setup", json{{"password", "a long instructor password"}, {"code", wrong}}.dump(), "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 403) << r->body;
  EXPECT_EQ(json::parse(client.Get("/api/setup")->body)["password_set"], false) << "nothing was set";
  r = client.Post("/api/setup", json{{"password", "a long instructor password"}, {"code", code}}.dump(), "application/json");
  ASSERT_TRUE(r) << httplib::to_string(r.error());
  ASSERT_EQ(r->status, 200) << r->body;
  EXPECT_EQ(json::parse(client.Get("/api/setup")->body)["code_needed"], false) << "the code is used up";
  const std::string cookie = r->get_header_value("Set-Cookie");
  EXPECT_NE(cookie.find("; Secure"), std::string::npos) << cookie;
  r = client.Get("/api/status", {{"Cookie", cookie.substr(0, cookie.find(';'))}});
  ASSERT_TRUE(r);
  const json status = json::parse(r->body);
  EXPECT_EQ(status["web"]["tls"], true);
  EXPECT_EQ(status["web"]["certificate_sha256"], first.fingerprint);
  EXPECT_EQ(status["web"]["setup_code_needed"], false);
  EXPECT_GT(status["process"]["resident_mb"].get<double>(), 10.0) << status.dump();
  EXPECT_EQ(status["process"]["allocator"], TOUCHSHELLD_ALLOCATOR) << "the daemon's malloc (firmware/app/CMakeLists.txt)";
  EXPECT_GT(status["process"]["threads"].get<int>(), 4);
  EXPECT_GT(status["process"]["open_files"].get<int>(), 3);

  // Plain HTTP on the same port gets no page.
  httplib::Client plain("127.0.0.1", first.port);
  plain.set_read_timeout(5, 0);
  auto p = plain.Get("/api/setup");
  EXPECT_TRUE(!p || p->status != 200);

  // The next boot keeps the certificate: the instructor checks its fingerprint once.
  first.daemon->signal(SIGTERM);
  EXPECT_EQ(first.daemon->wait_exit(30s), 0);
  Started second = start_daemon(board, dir.path(), "second.log");
  EXPECT_EQ(second.fingerprint, first.fingerprint);
  EXPECT_NE(second.daemon->log().find("the box's certificate"), std::string::npos);
  EXPECT_EQ(second.daemon->log().find("setup code"), std::string::npos) << "a password is set: no setup code";
}

// The status code of one POST /api/setup from `from` (a loopback address of its own).
int post_setup_from(int port, const std::string& from, const std::string& code) {
  testing::RawClient c(port, from);
  const std::string body = json{{"password", "a long instructor password"}, {"code", code}}.dump();
  c.send_text("POST /api/setup HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\nContent-Length: " +
              std::to_string(body.size()) + "\r\nConnection: close\r\n\r\n" + body);
  const std::string reply = c.receive(10s);
  return reply.rfind("HTTP/1.1 ", 0) == 0 ? std::stoi(reply.substr(9, 3)) : -1;
}

// Many addresses each under the limit of 5 a minute still guess the code 10 times a minute
// at most, in all (plain HTTP here, so that raw sockets can come from addresses of their own).
TEST(Https, WrongSetupCodesFromManyAddressesAreLimitedInAll) {
  testing::TempDir dir;
  Started box = start_daemon(networked_board(dir.path(), false), dir.path(), "box.log", "http");
  httplib::Client client("127.0.0.1", box.port);
  client.set_read_timeout(30, 0);
  const std::string code = shown_setup_code(client, *box.daemon);
  ASSERT_FALSE(code.empty()) << box.daemon->log();
  const std::string wrong = code == "000 000" ? "000 001" : "000 000";
  for (int k = 0; k < 10; ++k) {
    EXPECT_EQ(post_setup_from(box.port, "127.0.2." + std::to_string(1 + k / 4), wrong), 403) << "guess " << k;  // 4 from each address
  }
  EXPECT_EQ(post_setup_from(box.port, "127.0.2.9", code), 429) << "the eleventh guess in a minute, even a right one, waits";
  EXPECT_EQ(json::parse(client.Get("/api/setup")->body)["password_set"], false);
}

// The button held for 2 s proves presence as the code does, for a minute; before it, no
// code is no setup.
TEST(Https, TheButtonHeldProvesPresenceForTheFirstPassword) {
  testing::TempDir dir;
  Started box = start_daemon(networked_board(dir.path(), false), dir.path(), "box.log", "http", {"TOUCHSHELL_TEST_PRESS_BUTTON_AT_S=6"});
  httplib::Client client("127.0.0.1", box.port);
  client.set_read_timeout(30, 0);
  ASSERT_FALSE(shown_setup_code(client, *box.daemon).empty()) << box.daemon->log();
  EXPECT_EQ(json::parse(client.Get("/api/setup")->body)["button_pressed"], false);
  auto r = client.Post("/api/setup", json{{"password", "a long instructor password"}, {"code", ""}}.dump(), "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 403) << "no code and no button: no setup; " << r->body;
  ASSERT_TRUE(box.daemon->wait_for_log("the button was held: for a minute", 60s)) << box.daemon->log();
  EXPECT_EQ(box.daemon->log().find("recalibration requested by the button"), std::string::npos) << "the press was for the setup";
  EXPECT_EQ(json::parse(client.Get("/api/setup")->body)["button_pressed"], true);
  r = client.Post("/api/setup", json{{"password", "a long instructor password"}, {"code", ""}}.dump(), "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200) << r->body;
  EXPECT_EQ(json::parse(client.Get("/api/setup")->body)["password_set"], true);
}

// Held through the start for 10 s, the button resets the instructor password: every session
// ends, and the next password needs a new setup code.
TEST(Https, TheButtonHeldThroughTheStartResetsThePasswordAndEndsEverySession) {
  testing::TempDir dir;
  const auto board = networked_board(dir.path(), false);
  std::string cookie;
  {
    Started first = start_daemon(board, dir.path(), "first.log", "http");
    httplib::Client client("127.0.0.1", first.port);
    client.set_read_timeout(30, 0);
    const std::string code = shown_setup_code(client, *first.daemon);
    ASSERT_FALSE(code.empty()) << first.daemon->log();
    auto r = client.Post("/api/setup", json{{"password", "a long instructor password"}, {"code", code}}.dump(), "application/json");
    ASSERT_TRUE(r && r->status == 200);
    cookie = r->get_header_value("Set-Cookie");
    cookie = cookie.substr(0, cookie.find(';'));
    first.daemon->signal(SIGTERM);
    ASSERT_EQ(first.daemon->wait_exit(30s), 0);
  }
  Started second = start_daemon(board, dir.path(), "second.log", "http", {"TOUCHSHELL_TEST_PRESS_BUTTON_AT_S=0", "TOUCHSHELL_TEST_HOLD_BUTTON_S=11"});
  httplib::Client client("127.0.0.1", second.port);
  client.set_read_timeout(30, 0);
  EXPECT_EQ(client.Get("/api/status", {{"Cookie", cookie}})->status, 200) << "the session survived the restart";
  ASSERT_TRUE(second.daemon->wait_for_log("the instructor password is reset", 60s)) << second.daemon->log();
  EXPECT_EQ(second.daemon->log().find("recalibration requested by the button"), std::string::npos) << "a reset is not also a recalibration";
  EXPECT_EQ(client.Get("/api/status", {{"Cookie", cookie}})->status, 401) << "the reset ended the session";
  const json setup = json::parse(client.Get("/api/setup")->body);
  EXPECT_EQ(setup["password_set"], false);
  EXPECT_EQ(setup["code_needed"], true);
  auto r = client.Post("/api/login", R"({"password": "a long instructor password"})", "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 409) << "the old password is gone: " << r->body;
  const std::string code = shown_setup_code(client, *second.daemon, "needs the setup code ([0-9]{3} [0-9]{3})");
  ASSERT_FALSE(code.empty()) << second.daemon->log();
  r = client.Post("/api/setup", json{{"password", "another long password"}, {"code", code}}.dump(), "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200) << r->body;
}

TEST(Https, AKeyWithoutItsCertificateIsAnErrorNamingIt) {
  testing::TempDir dir;
  const auto board = networked_board(dir.path());
  std::filesystem::create_directories(dir.path() / "state/tls");
  std::ofstream(dir.path() / "state/tls/key.pem") << "-----BEGIN PRIVATE KEY-----\n";
  testing::BackgroundProgram daemon({TOUCHSHELLD_PATH, "--board", board.string(), "--state-dir", (dir.path() / "state").string(), "--first-boot-calibration",
                                     "false", "--web-port", "0"},
                                    dir.path() / "daemon.log");
  EXPECT_NE(daemon.wait_exit(60s), 0);
  EXPECT_NE(daemon.log().find("key.pem is there without"), std::string::npos) << daemon.log();
}

}  // namespace
}  // namespace touchshell
