// Reading requests: JSON bodies, typed fields, cookies, ids and CSV fields.
#include "touchshell/web/request.h"

#include <gtest/gtest.h>

namespace touchshell::web {
namespace {

int status_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const ApiError& e) {
    return e.status;
  }
  return 0;
}

std::string field_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const ApiError& e) {
    return e.field;
  }
  return "";
}

TEST(Request, BodiesMustBeJsonObjectsSentAsJson) {
  EXPECT_TRUE(json_object_body("", "").empty());
  EXPECT_EQ(json_object_body(R"({"a": 1})", "application/json; charset=utf-8")["a"], 1);
  EXPECT_EQ(status_of([] { json_object_body("{", "application/json"); }), 400);
  EXPECT_EQ(status_of([] { json_object_body("[1]", "application/json"); }), 422);
  EXPECT_EQ(status_of([] { json_object_body(R"({"a": 1})", "text/plain"); }), 415);
  EXPECT_EQ(status_of([] { json_object_body(R"({"a": 1})", "application/x-www-form-urlencoded"); }), 415);
}

TEST(Request, FieldsAreCheckedForTypeAndRangeAndNamed) {
  const nlohmann::json j = {{"n", 3}, {"x", 2.5}, {"b", true}, {"s", "hi"}, {"f", 1.5}};
  EXPECT_EQ(int_field(j, "n", 0, 5), 3);
  EXPECT_EQ(int_field(j, "missing", 0, 5, 4), 4);
  EXPECT_EQ(status_of([&] { int_field(j, "n", 4, 5); }), 422);
  EXPECT_EQ(field_of([&] { int_field(j, "n", 4, 5); }), "n");
  EXPECT_EQ(status_of([&] { int_field(j, "f", 0, 5); }), 422);  // not an integer
  EXPECT_EQ(status_of([&] { int_field(j, "s", 0, 5); }), 422);
  EXPECT_EQ(status_of([&] { int_field(j, "missing", 0, 5); }), 422);
  EXPECT_DOUBLE_EQ(number_field(j, "x", 0, 5), 2.5);
  EXPECT_EQ(status_of([&] { number_field(j, "x", 3, 5); }), 422);
  EXPECT_TRUE(bool_field(j, "b"));
  EXPECT_EQ(status_of([&] { bool_field(j, "n"); }), 422);
  EXPECT_EQ(string_field(j, "s", 10), "hi");
  EXPECT_EQ(status_of([&] { string_field(j, "s", 1); }), 422);
  EXPECT_EQ(status_of([&] { string_field(j, "n", 10); }), 422);
  EXPECT_NO_THROW(only_keys(j, {"n", "x", "b", "s", "f"}));
  EXPECT_EQ(field_of([&] { only_keys(j, {"n", "x", "b", "s"}); }), "f");
}

TEST(Request, CookiesAreFoundByName) {
  EXPECT_EQ(cookie_value("a=1; ts_session=abc; b=2", "ts_session"), "abc");
  EXPECT_EQ(cookie_value("ts_session=abc", "ts_session"), "abc");
  EXPECT_EQ(cookie_value("xts_session=abc", "ts_session"), "");
  EXPECT_EQ(cookie_value("", "ts_session"), "");
}

TEST(Request, AHostIsThisApplianceByAddressLocalhostOrItsNames) {
  const std::vector<std::string> names = {"touchshell-3", "touchshell-3.local"};
  for (const char* host : {"127.0.0.1", "127.0.0.1:8080", "10.0.4.17:8080", "localhost", "LocalHost:8080", "[::1]:8080", "[fe80::1]",
                           "touchshell-3", "TOUCHSHELL-3.local:8080"}) {
    EXPECT_TRUE(host_is_this_appliance(host, names)) << host;
  }
  // Another site's name (DNS rebinding), a name that only starts like ours, nothing, junk.
  for (const char* host : {"evil.example", "evil.example:8080", "touchshell-3.local.evil.example", "touchshell", "", "[::1", "[nonsense]:80",
                           "127.0.0.1.evil.example"}) {
    EXPECT_FALSE(host_is_this_appliance(host, names)) << host;
  }
  EXPECT_FALSE(host_is_this_appliance("touchshell-3", {}));
}

TEST(Request, IdsArePositiveIntegersAndAnythingElseIsNotFound) {
  EXPECT_EQ(id_parameter("42"), 42);
  for (const char* bad : {"0", "-1", "4x", "", "1e3", "99999999999999999999"}) EXPECT_EQ(status_of([&] { id_parameter(bad); }), 404) << bad;
}

TEST(Request, CsvFieldsAreQuotedOnlyWhenNeeded) {
  EXPECT_EQ(csv_field("cheek_left"), "cheek_left");
  EXPECT_EQ(csv_field("a,b"), "\"a,b\"");
  EXPECT_EQ(csv_field(R"({"text":"hi"})"), R"("{""text"":""hi""}")");
  EXPECT_EQ(csv_field("two\nlines"), "\"two\nlines\"");
}

}  // namespace
}  // namespace touchshell::web
