#pragma once
// The instructor's password, login sessions and the login rate limit.
//
// The password is kept only as a libsodium crypto_pwhash_str hash (Argon2id, with
// libsodium's "interactive" limits: about 0.1 s and 64 MiB here, enough against guessing
// on a box that rate-limits logins anyway). Sessions are random tokens, held and stored
// only as their BLAKE2b digests: a restart (a power cut in the middle of a class) keeps
// everybody logged in, and a copy of the store holds no usable cookie.

#include <chrono>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "touchshell/core/result.h"

namespace touchshell::web {

// 8 to 256 characters and not one of the commonest passwords; the error says which.
Status validate_new_password(std::string_view password);
// One of the commonest passwords (case aside), one character repeated, or a run such as
// "12345678" or "hgfedcba". Pure.
bool is_common_password(std::string_view password);
Result<std::string> hash_password(std::string_view password);
bool verify_password(const std::string& hash, std::string_view password);

// 32 random bytes, as 64 hex digits.
std::string random_token();
// Six random digits as "123 456": the setup code a box on the network shows on its projector.
std::string make_setup_code();

using WallSeconds = double;  // seconds on any monotonic clock; the callers pass "now"

// BLAKE2b-256 of a token, as 64 hex digits.
std::string token_digest(std::string_view token);

struct LoginSession {
  std::string token, csrf;  // token: "" inside the table, which keys by its digest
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
  // Every session but `token`'s ends (the password changed: whoever knew the old one is out).
  void remove_all_but(const std::string& token);
  // The live sessions, by digest, with wall-clock expiry (`unix_now`: seconds since 1970),
  // for the store; restore() takes them back at the next start, and how many it kept.
  nlohmann::json to_json(WallSeconds now, double unix_now);
  size_t restore(const nlohmann::json& list, WallSeconds now, double unix_now);

 private:
  std::mutex mutex_;
  std::map<std::string, LoginSession> sessions_;
  double lifetime_s_;
  size_t capacity_;
};

// Login attempts per client address: after `max_failures` attempts without a success within
// `window_s`, logins are refused until the oldest of them is older than the window. An
// attempt counts when it starts (attempt()), so that many at once cannot slip past the
// limit while their passwords are being checked; a success forgets the address. Pure apart
// from its own state; thread-safe. At most `max_addresses` are remembered: while that many
// have failed within the window, an attempt from another address waits too (a flood from
// more addresses than that must not make the table forget a locked one).
class LoginLimiter {
 public:
  LoginLimiter(int max_failures = 5, double window_s = 60, size_t max_addresses = 4096)
      : max_failures_(max_failures), window_s_(window_s), max_addresses_(max_addresses) {}
  // Seconds until this address may try again; nullopt: it may now.
  std::optional<double> retry_after(const std::string& address, WallSeconds now);
  // Checks and counts an attempt in one step: nullopt when it may go ahead (and it is
  // counted), else the seconds to wait (and it is not).
  std::optional<double> attempt(const std::string& address, WallSeconds now);
  void failed(const std::string& address, WallSeconds now);
  void succeeded(const std::string& address);

 private:
  // With mutex_ held:
  void forget_old(const std::string& address, WallSeconds now);
  void record(const std::string& address, WallSeconds now);
  std::optional<double> locked_for(const std::string& address, WallSeconds now);
  std::optional<double> full_for(const std::string& address, WallSeconds now);  // the wait while the table is full of others
  std::map<std::string, std::vector<WallSeconds>>::iterator quietest();  // the address whose newest failure is oldest; not empty
  std::mutex mutex_;
  std::map<std::string, std::vector<WallSeconds>> failures_;
  int max_failures_;
  double window_s_;
  size_t max_addresses_;
};

// Password checks one at a time (each takes 64 MiB and a tenth of a second: a crowd of them
// must not take the box's memory and cores from sensing), with at most `max_waiting`
// waiting behind the one running. Past that a check is refused at once, so that a flood of
// logins holds a few of the server's threads, not all of them. Thread-safe.
class PasswordCheckGate {
 public:
  explicit PasswordCheckGate(size_t max_waiting = 4) : max_waiting_(max_waiting) {}
  // check()'s answer when its turn came; nullopt when the queue was full (check() not run).
  std::optional<bool> run(const std::function<bool()>& check);
  // Checks running and waiting now.
  size_t queued() const;

 private:
  mutable std::mutex count_mutex_;
  std::mutex check_mutex_;
  size_t queued_ = 0;  // running and waiting
  size_t max_waiting_;
};

// Constant-time comparison (tokens).
bool same_secret(std::string_view a, std::string_view b);

}  // namespace touchshell::web
