// The instructor's password, login sessions and the login rate limit.
#include "touchshell/web/auth.h"

#include <gtest/gtest.h>

#include <atomic>
#include <future>
#include <thread>

namespace touchshell::web {
namespace {

TEST(Auth, APasswordIsKeptOnlyAsAHashThatVerifiesItAndNothingElse) {
  auto hash = hash_password("correct horse");
  ASSERT_TRUE(hash) << hash.error().message;
  EXPECT_EQ(hash->find("correct horse"), std::string::npos);
  EXPECT_EQ(hash->rfind("$argon2id$", 0), 0u) << *hash;
  EXPECT_TRUE(verify_password(*hash, "correct horse"));
  EXPECT_FALSE(verify_password(*hash, "correct horsE"));
  EXPECT_FALSE(verify_password(*hash, ""));
  EXPECT_FALSE(verify_password("", "correct horse"));
  // Salted: the same password hashes differently twice.
  EXPECT_NE(*hash, *hash_password("correct horse"));
}

TEST(Auth, NewPasswordsHaveALengthBetween8And256) {
  EXPECT_FALSE(validate_new_password("short"));
  EXPECT_NE(validate_new_password("short").error().message.find("at least 8"), std::string::npos);
  EXPECT_TRUE(validate_new_password("eight ch"));
  EXPECT_FALSE(validate_new_password(std::string(257, 'x')));
}

TEST(Auth, TheCommonestPasswordsAreRefusedWhateverTheirCase) {
  for (const char* common : {"password", "Password1", "12345678", "87654321", "aaaaaaaa", "abcdefgh", "qwertyuiop", "iloveyou", "P@ssw0rd",
                             "touchshell"}) {
    EXPECT_TRUE(is_common_password(common)) << common;
    const Status s = validate_new_password(common);
    ASSERT_FALSE(s) << common;
    EXPECT_NE(s.error().message.find("commonest"), std::string::npos) << s.error().message;
  }
  for (const char* fine : {"correct horse battery", "eight ch", "Tr0ub4dor&3x", "12345679"}) {
    EXPECT_FALSE(is_common_password(fine)) << fine;
    EXPECT_TRUE(validate_new_password(fine)) << fine;
  }
}

TEST(Auth, TokensAreRandomAndComparedInConstantTime) {
  const std::string a = random_token(), b = random_token();
  EXPECT_EQ(a.size(), 64u);
  EXPECT_NE(a, b);
  EXPECT_TRUE(same_secret(a, a));
  EXPECT_FALSE(same_secret(a, b));
  EXPECT_FALSE(same_secret(a, a.substr(1)));
  EXPECT_FALSE(same_secret("", ""));  // a missing header never matches
}

TEST(SessionTable, SessionsAreFoundUntilTheyExpireOrAreRemoved) {
  SessionTable table(100, 3);
  const LoginSession s = table.create(0);
  ASSERT_TRUE(table.find(s.token, 50));
  EXPECT_EQ(table.find(s.token, 50)->csrf, s.csrf);
  EXPECT_NE(s.token, s.csrf);
  EXPECT_FALSE(table.find(s.token, 100));  // expired
  const LoginSession t = table.create(200);
  table.remove(t.token);
  EXPECT_FALSE(table.find(t.token, 201));
  EXPECT_FALSE(table.find("not a token", 201));
}

TEST(SessionTable, PastItsCapacityTheSessionClosestToExpiryGoes) {
  SessionTable table(100, 2);
  const LoginSession first = table.create(0), second = table.create(1), third = table.create(2);
  EXPECT_FALSE(table.find(first.token, 3));
  EXPECT_TRUE(table.find(second.token, 3));
  EXPECT_TRUE(table.find(third.token, 3));
}

TEST(SessionTable, SessionsOutliveARestartThroughTheStoreAsDigestsOnly) {
  SessionTable before(100, 8);
  const LoginSession kept = before.create(10), ended = before.create(11);
  before.remove(ended.token);
  // The monotonic clock starts again at a boot; the wall clock goes on (1000 s later here).
  const nlohmann::json stored = before.to_json(20, 1'000'000);
  ASSERT_EQ(stored.size(), 1u);
  EXPECT_EQ(stored.dump().find(kept.token), std::string::npos) << "the token itself is not stored";
  EXPECT_EQ(stored[0]["token_blake2b"], token_digest(kept.token));
  EXPECT_DOUBLE_EQ(stored[0]["expires_unix"].get<double>(), 1'000'000 + 90);
  SessionTable after(100, 8);
  EXPECT_EQ(after.restore(stored, 5, 1'000'030), 1u);
  auto found = after.find(kept.token, 5);
  ASSERT_TRUE(found);
  EXPECT_EQ(found->csrf, kept.csrf);
  EXPECT_EQ(found->token, kept.token);
  EXPECT_FALSE(after.find(ended.token, 5));
  EXPECT_TRUE(after.find(kept.token, 5 + 59));
  EXPECT_FALSE(after.find(kept.token, 5 + 61)) << "it ends when it would have: 60 s were left";
}

TEST(SessionTable, RestoringSkipsExpiredAndMalformedEntriesAndAClockSetBackCannotStretchOne) {
  SessionTable table(100, 8);
  const nlohmann::json stored = nlohmann::json::parse(R"([
    {"token_blake2b": "aa", "csrf": "c1", "expires_unix": 500},
    {"token_blake2b": "bb", "csrf": "c2"},
    "not an object",
    {"token_blake2b": "cc", "csrf": "c3", "expires_unix": 1000000}
  ])");
  EXPECT_EQ(table.restore(stored, 0, 1000), 1u) << "only cc: aa expired, bb has no expiry";
  EXPECT_EQ(table.restore(nlohmann::json::object(), 0, 1000), 0u);
  const nlohmann::json now = table.to_json(0, 1000);
  ASSERT_EQ(now.size(), 1u);
  EXPECT_DOUBLE_EQ(now[0]["expires_unix"].get<double>(), 1000 + 100) << "at most the lifetime, whatever the stored time";
}

TEST(LoginLimiter, FiveFailuresInAMinuteLockTheAddressUntilTheOldestAgesOut) {
  LoginLimiter limiter(5, 60);
  for (int i = 0; i < 4; ++i) {
    EXPECT_FALSE(limiter.retry_after("10.0.0.1", i)) << i;
    limiter.failed("10.0.0.1", i);
  }
  EXPECT_FALSE(limiter.retry_after("10.0.0.1", 4));
  limiter.failed("10.0.0.1", 4);
  ASSERT_TRUE(limiter.retry_after("10.0.0.1", 5));
  EXPECT_DOUBLE_EQ(*limiter.retry_after("10.0.0.1", 5), 55.0);  // the failure at 0 counts until 60
  EXPECT_FALSE(limiter.retry_after("10.0.0.2", 5));             // per address
  EXPECT_FALSE(limiter.retry_after("10.0.0.1", 60.5));           // the first has aged out
  // A success forgets the failures.
  limiter.failed("10.0.0.3", 0);
  limiter.succeeded("10.0.0.3");
  for (int i = 0; i < 4; ++i) limiter.failed("10.0.0.3", 1);
  EXPECT_FALSE(limiter.retry_after("10.0.0.3", 2));
}

TEST(LoginLimiter, AttemptsCountWhenTheyStartSoThatManyAtOnceCannotSlipPast) {
  LoginLimiter limiter(5, 60);
  for (int i = 0; i < 5; ++i) EXPECT_FALSE(limiter.attempt("10.0.0.1", 0)) << i;  // five in flight at once
  EXPECT_TRUE(limiter.attempt("10.0.0.1", 0));                                     // the sixth waits
  limiter.succeeded("10.0.0.1");                                                   // one of them was right
  EXPECT_FALSE(limiter.attempt("10.0.0.1", 1));
}

TEST(LoginLimiter, AFloodOfAddressesIsBounded) {
  LoginLimiter limiter(5, 60, 3);
  for (int i = 0; i < 10; ++i) limiter.failed("10.0.0." + std::to_string(i), 0);
  for (int k = 0; k < 5; ++k) limiter.failed("10.0.1.1", 0);
  EXPECT_TRUE(limiter.retry_after("10.0.1.1", 1));  // the newest is remembered
}

// More addresses than the table holds cannot push a locked one out: while it is full of
// addresses that failed within the window, a new one waits until the first of them ages out.
TEST(LoginLimiter, AFloodFromMoreAddressesThanItHoldsMakesNewOnesWaitAndForgetsNoLockedOne) {
  LoginLimiter limiter(5, 60, 4);
  for (int k = 0; k < 5; ++k) EXPECT_FALSE(limiter.attempt("10.0.0.1", 0));
  ASSERT_TRUE(limiter.attempt("10.0.0.1", 1)) << "locked";
  for (int i = 2; i <= 4; ++i) EXPECT_FALSE(limiter.attempt("10.0.0." + std::to_string(i), 10.0 * i)) << i;
  const auto wait = limiter.attempt("10.0.9.9", 45);
  ASSERT_TRUE(wait) << "the table is full: a new address waits";
  EXPECT_DOUBLE_EQ(*wait, 15.0) << "until the quietest (the locked one, last failed at 0) ages out at 60";
  for (int i = 0; i < 100; ++i) EXPECT_TRUE(limiter.attempt("10.1.0." + std::to_string(i), 46));
  EXPECT_TRUE(limiter.retry_after("10.0.0.1", 50)) << "still locked after the flood";
  EXPECT_FALSE(limiter.attempt("10.0.0.3", 50)) << "an address it remembers goes on";
  EXPECT_FALSE(limiter.attempt("10.0.9.9", 61)) << "once one has aged out, a new address has room";
}

// One check runs, `max_waiting` wait behind it, and the next is refused at once without
// running; once the queue drains, checks go through again.
TEST(PasswordCheckGate, OneRunsSomeWaitAndTheRestAreRefusedAtOnce) {
  PasswordCheckGate gate(1);
  std::promise<void> release;
  std::shared_future<void> released = release.get_future().share();
  std::atomic<int> started{0};
  const auto slow_check = [&] {
    ++started;
    released.wait();
    return true;
  };
  std::thread running([&] { EXPECT_EQ(gate.run(slow_check), std::optional<bool>(true)); });
  while (started.load() < 1) std::this_thread::yield();
  std::thread waiting([&] { EXPECT_EQ(gate.run(slow_check), std::optional<bool>(true)); });
  while (gate.queued() < 2) std::this_thread::yield();  // the second is waiting
  bool ran = false;
  EXPECT_EQ(gate.run([&] { return ran = true; }), std::nullopt);
  EXPECT_FALSE(ran);
  release.set_value();
  running.join();
  waiting.join();
  EXPECT_EQ(started.load(), 2);
  EXPECT_EQ(gate.run([] { return false; }), std::optional<bool>(false));
}

}  // namespace
}  // namespace touchshell::web
