#include "touchshell/core/log.h"

#include <gtest/gtest.h>

namespace touchshell::log {
namespace {

TEST(LogLevelSpec, ParsesCategoriesAndAGlobalLevel) {
  auto parsed = parse_level_spec("info,board:debug,raycast:trace");
  ASSERT_TRUE(parsed) << parsed.error().message;
  ASSERT_EQ(parsed->size(), 3u);
  EXPECT_EQ((*parsed)[0].category, "");
  EXPECT_EQ((*parsed)[0].level, spdlog::level::info);
  EXPECT_EQ((*parsed)[1].category, "board");
  EXPECT_EQ((*parsed)[1].level, spdlog::level::debug);
  EXPECT_EQ((*parsed)[2].level, spdlog::level::trace);
}

TEST(LogLevelSpec, NamesAnUnknownCategory) {
  auto parsed = parse_level_spec("bord:debug");
  ASSERT_FALSE(parsed);
  EXPECT_NE(parsed.error().message.find("unknown category 'bord'"), std::string::npos);
}

TEST(LogLevelSpec, NamesAnUnknownLevel) {
  auto parsed = parse_level_spec("board:loud");
  ASSERT_FALSE(parsed);
  EXPECT_NE(parsed.error().message.find("unknown level 'loud'"), std::string::npos);
  EXPECT_TRUE(parse_level_spec("board:off"));
}

TEST(LogLevelSpec, AppliesToCategoriesAtRunTime) {
  ASSERT_TRUE(apply_level_spec("info"));
  EXPECT_EQ(category("mesh").level(), spdlog::level::info);
  ASSERT_TRUE(apply_level_spec("mesh:trace"));
  EXPECT_EQ(category("mesh").level(), spdlog::level::trace);
  EXPECT_EQ(category("board").level(), spdlog::level::info);
  ASSERT_TRUE(apply_level_spec("warn"));  // a global level resets the per-category ones
  EXPECT_EQ(category("mesh").level(), spdlog::level::warn);
  ASSERT_TRUE(apply_level_spec("info"));
}

TEST(LogCategory, UnknownNameIsAProgrammingError) {
  EXPECT_THROW(category("no-such-module"), std::logic_error);
}

}  // namespace
}  // namespace touchshell::log
