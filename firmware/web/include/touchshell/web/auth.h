#pragma once
// The instructor's password, login sessions and the login rate limit.
//
// The password is kept only as a libsodium crypto_pwhash_str hash (Argon2id, with
// libsodium's "interactive" limits: about 0.1 s and 64 MiB here, enough against guessing
// on a box that rate-limits logins anyway). Sessions are random tokens held in memory: a
// restart logs everybody out, which is what an appliance that just rebooted should do.

#include <chrono>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "touchshell/core/result.h"

namespace touchshell::web {

// 8 to 256 characters; the error says which limit.
Status validate_new_password(std::string_view password);
Result<std::string> hash_password(std::string_view password);
bool verify_password(const std::string& hash, std::string_view password);

// 32 random bytes, as 64 hex digits.
std::string random_token();

using WallSeconds = double;  // seconds on any monotonic clock; the callers pass "now"

struct LoginSession {
  std::string token, csrf;
  WallSeconds expires = 0;
};

// The logged-in sessions. Thread-safe.
class SessionTable {
 public:
  explicit SessionTable(double lifetime_s = 12 * 3600, size_t capacity = 64) : lifetime_s_(lifetime_s), capacity_(capacity) {}
  // A new session; past the capacity the one closest to expiry is dropped.
  LoginSession create(WallSeconds now);
  std::optional<LoginSession> find(const std::string& token, WallSeconds now);
  void remove(const std::string& token);

 private:
  std::mutex mutex_;
  std::map<std::string, LoginSession> sessions_;
  double lifetime_s_;
  size_t capacity_;
};

// Failed logins per client address: after `max_failures` within `window_s`, logins are
// refused until the oldest of them is older than the window. Pure apart from its own state;
// thread-safe.
class LoginLimiter {
 public:
  LoginLimiter(int max_failures = 5, double window_s = 60) : max_failures_(max_failures), window_s_(window_s) {}
  // Seconds until this address may try again; nullopt: it may now.
  std::optional<double> retry_after(const std::string& address, WallSeconds now);
  void failed(const std::string& address, WallSeconds now);
  void succeeded(const std::string& address);

 private:
  void forget_old(const std::string& address, WallSeconds now);
  std::mutex mutex_;
  std::map<std::string, std::vector<WallSeconds>> failures_;
  int max_failures_;
  double window_s_;
};

// Constant-time comparison (tokens).
bool same_secret(std::string_view a, std::string_view b);

}  // namespace touchshell::web
