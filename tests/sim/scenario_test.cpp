#include "touchshell/sim/scenario.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "test_support.h"

namespace touchshell::sim {
namespace {

using nlohmann::json;

TEST(ParseScenario, ReadsKeysAndCarriesPositionAndHeight) {
  const json doc = json::parse(R"({"seed": 4, "actors": [
      {"name": "a", "keys": [{"t": 0, "at": {"spot": "chin"}, "height_mm": 5}, {"t": 0.5},
                             {"t": 1, "at": {"pro2": [900, 500]}, "height_mm": 0}]},
      {"kind": "palm", "glove": true, "keys": [{"t": 0.2, "at": {"rig_mm": [1, 2, 3]}}]}]})");
  auto s = parse_scenario(doc, "test.json");
  ASSERT_TRUE(s) << s.error().message;
  EXPECT_EQ(s->seed, 4u);
  ASSERT_EQ(s->actors.size(), 2u);
  EXPECT_EQ(s->actors[0].keys.size(), 3u);
  EXPECT_FALSE(s->actors[0].keys[1].at);
  EXPECT_TRUE(std::holds_alternative<Pro2Target>(*s->actors[0].keys[2].at));
  EXPECT_EQ(s->actors[1].kind, ActorKind::palm);
  EXPECT_TRUE(s->actors[1].glove);
  EXPECT_EQ(*s->actors[1].keys[0].height_mm, 0.0);  // the first key defaults to contact
  EXPECT_DOUBLE_EQ(s->duration_s(), 1.0);
}

TEST(ParseScenario, ErrorsNameTheField) {
  auto expect_error = [](const char* text, const char* message) {
    auto s = parse_scenario(json::parse(text), "s.json");
    ASSERT_FALSE(s) << text;
    EXPECT_NE(s.error().message.find(message), std::string::npos) << s.error().message;
  };
  expect_error(R"({"actors": [{"keys": [{"t": 1, "at": {"spot": "x"}}, {"t": 0.5}]}]})",
               "s.json: actors[0].keys[1].t: keys must be in increasing time");
  expect_error(R"({"actors": [{"keys": [{"t": 0}]}]})", "actors[0].keys[0].at: missing");
  expect_error(R"({"actors": [{"kind": "elbow", "keys": []}]})", "actors[0].kind: unknown kind \"elbow\"");
  expect_error(R"({"actors": [{"keys": [{"t": 0, "at": {"pro2": [1]}}]}]})", "actors[0].keys[0].at.pro2: expected [u, v]");
  expect_error(R"({"actors": [{"keys": [{"t": 0, "at": {"spot": "chin"}, "height_mm": -1}]}]})",
               "actors[0].keys[0].height_mm");
  expect_error(R"({"actor": []})", "s.json: actor: unknown field");
  expect_error(R"({"actors": [{"name": 5, "keys": [{"t": 0, "at": {"spot": "chin"}}]}]})",
               "actors[0].name: expected a string, got 5");
  expect_error(R"({"actors": [{"keys": [{"t": 1e300, "at": {"spot": "chin"}}]}]})", "actors[0].keys[0].t");
}

TEST(LoadScenario, TheShippedScenariosParse) {
  for (const char* name : {"touch-and-hover.json", "drag-and-spread.json"}) {
    auto s = load_scenario(testing::source_dir() / "board/sim/scenarios" / name);
    EXPECT_TRUE(s) << name << ": " << (s ? "" : s.error().message);
  }
}

}  // namespace
}  // namespace touchshell::sim
