#include "touchshell/web/auth.h"

#include <fmt/format.h>
#include <sodium.h>

#include <algorithm>
#include <cctype>
#include <string>
#include <vector>

namespace touchshell::web {
namespace {

bool sodium_ready() {
  static const bool ready = sodium_init() >= 0;
  return ready;
}

}  // namespace

bool is_common_password(std::string_view password) {
  std::string lower(password);
  std::transform(lower.begin(), lower.end(), lower.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  // One character again and again, or a run up or down the alphabet or the digits.
  const auto steps_by = [&](int step) {
    for (size_t i = 1; i < lower.size(); ++i) {
      if (lower[i] - lower[i - 1] != step) return false;
    }
    return true;
  };
  if (steps_by(0) || steps_by(1) || steps_by(-1)) return true;
  // The commonest of at least 8 characters in the public breach lists (the NCSC's and
  // SecLists' top lists), and the words a box like this one invites. A short list by
  // design: it stops the first guesses, the login limit stops the rest.
  static constexpr std::string_view kCommon[] = {
      "password", "password1", "password12", "password123", "passw0rd", "p@ssw0rd", "p@ssword", "pa55word", "passport",
      "123456789", "1234567890", "0987654321", "987654321", "12341234", "12121212", "11223344", "1q2w3e4r", "1q2w3e4r5t",
      "1qaz2wsx", "zaq12wsx", "q1w2e3r4", "qazwsxedc", "1234qwer", "qwer1234", "qwertyui", "qwertyuiop", "qwerty12",
      "qwerty123", "qwerty1234", "asdfghjk", "asdfghjkl", "zxcvbnm1", "aa123456", "abc12345", "abcd1234", "a1b2c3d4",
      "iloveyou", "iloveyou1", "sunshine", "sunshine1", "princess", "princess1", "football", "football1", "baseball",
      "superman", "starwars", "whatever", "trustno1", "letmein1", "letmein123", "welcome1", "welcome123", "michelle",
      "computer", "jennifer", "liverpool", "chelsea1", "charlie1", "michael1", "jessica1", "babygirl1", "lovely123",
      "monkey123", "dragon123", "master123", "hello123", "shadow12", "changeme", "admin123", "administrator",
      "security", "hospital", "nurse123", "doctor123", "patient1", "touchshell", "instructor", "simulation",
  };
  return std::find(std::begin(kCommon), std::end(kCommon), lower) != std::end(kCommon);
}

Status validate_new_password(std::string_view password) {
  if (password.size() < 8) return make_error(fmt::format("password: at least 8 characters (this one has {})", password.size()));
  if (password.size() > 256) return make_error("password: at most 256 characters");
  if (is_common_password(password)) return make_error("password: one of the commonest passwords, guessed first; choose another");
  return {};
}

Result<std::string> hash_password(std::string_view password) {
  if (!sodium_ready()) return make_error("libsodium could not be initialised");
  char out[crypto_pwhash_STRBYTES];
  if (crypto_pwhash_str(out, password.data(), password.size(), crypto_pwhash_OPSLIMIT_INTERACTIVE, crypto_pwhash_MEMLIMIT_INTERACTIVE) != 0) {
    return make_error("hashing the password ran out of memory");
  }
  return std::string(out);
}

bool verify_password(const std::string& hash, std::string_view password) {
  if (!sodium_ready() || hash.empty()) return false;
  return crypto_pwhash_str_verify(hash.c_str(), password.data(), password.size()) == 0;
}

std::string random_token() {
  (void)sodium_ready();
  unsigned char bytes[32];
  randombytes_buf(bytes, sizeof bytes);
  char hex[sizeof bytes * 2 + 1];
  sodium_bin2hex(hex, sizeof hex, bytes, sizeof bytes);
  return hex;
}

std::string make_setup_code() {
  (void)sodium_ready();
  const uint32_t n = randombytes_uniform(1000000);
  return fmt::format("{:03} {:03}", n / 1000, n % 1000);
}

bool same_secret(std::string_view a, std::string_view b) {
  if (a.size() != b.size() || a.empty()) return false;
  (void)sodium_ready();
  return sodium_memcmp(a.data(), b.data(), a.size()) == 0;
}

std::string token_digest(std::string_view token) {
  (void)sodium_ready();
  unsigned char digest[32];
  crypto_generichash(digest, sizeof digest, reinterpret_cast<const unsigned char*>(token.data()), token.size(), nullptr, 0);
  char hex[sizeof digest * 2 + 1];
  sodium_bin2hex(hex, sizeof hex, digest, sizeof digest);
  return hex;
}

LoginSession SessionTable::create(WallSeconds now) {
  LoginSession s{random_token(), random_token(), now + lifetime_s_};
  std::lock_guard lock(mutex_);
  std::erase_if(sessions_, [now](const auto& kv) { return kv.second.expires <= now; });
  while (sessions_.size() >= capacity_) {
    auto oldest = std::min_element(sessions_.begin(), sessions_.end(), [](const auto& a, const auto& b) { return a.second.expires < b.second.expires; });
    sessions_.erase(oldest);
  }
  sessions_[token_digest(s.token)] = {"", s.csrf, s.expires};
  return s;
}

std::optional<LoginSession> SessionTable::find(const std::string& token, WallSeconds now) {
  const std::string digest = token_digest(token);
  std::lock_guard lock(mutex_);
  auto it = sessions_.find(digest);
  if (it == sessions_.end()) return std::nullopt;
  if (it->second.expires <= now) {
    sessions_.erase(it);
    return std::nullopt;
  }
  LoginSession found = it->second;
  found.token = token;
  return found;
}

void SessionTable::remove(const std::string& token) {
  const std::string digest = token_digest(token);
  std::lock_guard lock(mutex_);
  sessions_.erase(digest);
}

void SessionTable::remove_all_but(const std::string& token) {
  const std::string digest = token_digest(token);
  std::lock_guard lock(mutex_);
  std::erase_if(sessions_, [&](const auto& entry) { return entry.first != digest; });
}

nlohmann::json SessionTable::to_json(WallSeconds now, double unix_now) {
  std::lock_guard lock(mutex_);
  nlohmann::json list = nlohmann::json::array();
  for (const auto& [digest, s] : sessions_) {
    if (s.expires > now) list.push_back({{"token_blake2b", digest}, {"csrf", s.csrf}, {"expires_unix", unix_now + (s.expires - now)}});
  }
  return list;
}

size_t SessionTable::restore(const nlohmann::json& list, WallSeconds now, double unix_now) {
  if (!list.is_array()) return 0;
  std::lock_guard lock(mutex_);
  size_t restored = 0;
  for (const nlohmann::json& e : list) {
    if (!e.is_object() || !e.contains("token_blake2b") || !e["token_blake2b"].is_string() || !e.contains("csrf") || !e["csrf"].is_string() ||
        !e.contains("expires_unix") || !e["expires_unix"].is_number()) {
      continue;
    }
    // A clock set back while the box was off must not stretch a session past its lifetime.
    const double left = std::min(e["expires_unix"].get<double>() - unix_now, lifetime_s_);
    if (left <= 0 || sessions_.size() >= capacity_) continue;
    sessions_[e["token_blake2b"].get<std::string>()] = {"", e["csrf"].get<std::string>(), now + left};
    ++restored;
  }
  return restored;
}

void LoginLimiter::forget_old(const std::string& address, WallSeconds now) {
  auto it = failures_.find(address);
  if (it == failures_.end()) return;
  std::erase_if(it->second, [&](WallSeconds t) { return t <= now - window_s_; });
  if (it->second.empty()) failures_.erase(it);
}

std::optional<double> LoginLimiter::locked_for(const std::string& address, WallSeconds now) {
  forget_old(address, now);
  auto it = failures_.find(address);
  if (it == failures_.end() || static_cast<int>(it->second.size()) < max_failures_) return std::nullopt;
  // Allowed again once enough failures have aged out of the window.
  const WallSeconds oldest_that_counts = it->second[it->second.size() - static_cast<size_t>(max_failures_)];
  return std::max(0.0, oldest_that_counts + window_s_ - now);
}

std::optional<double> LoginLimiter::retry_after(const std::string& address, WallSeconds now) {
  std::lock_guard lock(mutex_);
  return locked_for(address, now);
}

std::optional<double> LoginLimiter::full_for(const std::string& address, WallSeconds now) {
  if (failures_.contains(address) || failures_.size() < max_addresses_) return std::nullopt;
  std::erase_if(failures_, [&](const auto& entry) { return entry.second.back() <= now - window_s_; });
  if (failures_.size() < max_addresses_) return std::nullopt;
  return std::max(0.0, quietest()->second.back() + window_s_ - now);  // until the first of them ages out
}

std::map<std::string, std::vector<WallSeconds>>::iterator LoginLimiter::quietest() {
  return std::min_element(failures_.begin(), failures_.end(), [](const auto& a, const auto& b) { return a.second.back() < b.second.back(); });
}

void LoginLimiter::failed(const std::string& address, WallSeconds now) {
  std::lock_guard lock(mutex_);
  record(address, now);
}

void LoginLimiter::record(const std::string& address, WallSeconds now) {
  forget_old(address, now);
  if (full_for(address, now)) {
    // Only a failure reported without attempt() gets here: it pushes out the address that
    // has been quiet longest, not one locked a moment ago.
    failures_.erase(quietest());
  }
  auto& list = failures_[address];
  list.push_back(now);
  // Only the newest max_failures matter; a flood of tries does not grow memory.
  if (list.size() > static_cast<size_t>(max_failures_)) list.erase(list.begin(), list.end() - max_failures_);
}

std::optional<double> LoginLimiter::attempt(const std::string& address, WallSeconds now) {
  std::lock_guard lock(mutex_);
  if (auto wait = locked_for(address, now)) return wait;
  // A table full of addresses that failed within the window is a flood from more addresses
  // than it holds: a new one waits, so that none of them can push a locked one out.
  if (auto wait = full_for(address, now)) return wait;
  record(address, now);  // counted now; a success forgets it
  return std::nullopt;
}

void LoginLimiter::succeeded(const std::string& address) {
  std::lock_guard lock(mutex_);
  failures_.erase(address);
}

std::optional<bool> PasswordCheckGate::run(const std::function<bool()>& check) {
  {
    std::lock_guard lock(count_mutex_);
    if (queued_ > max_waiting_) return std::nullopt;
    ++queued_;
  }
  struct Leave {
    PasswordCheckGate& gate;
    ~Leave() {
      std::lock_guard lock(gate.count_mutex_);
      --gate.queued_;
    }
  } leave{*this};
  std::lock_guard lock(check_mutex_);
  return check();
}

size_t PasswordCheckGate::queued() const {
  std::lock_guard lock(count_mutex_);
  return queued_;
}

}  // namespace touchshell::web
