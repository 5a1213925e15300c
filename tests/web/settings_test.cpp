// The panel's settings: checked before anything changes, clamped with a reason.
#include "touchshell/web/settings.h"

#include <gtest/gtest.h>

#include "touchshell/web/request.h"

namespace touchshell::web {
namespace {

TEST(Settings, MissingValuesTakeTheirDefaults) {
  const auto values = settings_with_defaults(nlohmann::json::object());
  EXPECT_EQ(values["preview_fps"], 4.0);
  EXPECT_EQ(values["jpeg_quality"], 80);
  EXPECT_EQ(values["idle_life"], 1);  // the face lives unless the instructor stills it
  EXPECT_EQ(settings_schema_json().size(), setting_specs().size());
}

TEST(Settings, AValueOutOfRangeIsClampedAndReported) {
  const auto change = apply_settings(nlohmann::json{{"jpeg_quality", 60}}, nlohmann::json{{"preview_fps", 40}});
  EXPECT_EQ(change.values["preview_fps"], 10.0);
  EXPECT_EQ(change.values["jpeg_quality"], 60);  // kept
  ASSERT_EQ(change.adjusted.size(), 1u);
  EXPECT_EQ(change.adjusted[0]["key"], "preview_fps");
  EXPECT_EQ(change.adjusted[0]["why"], "at most 10");
}

TEST(Settings, AnUnknownKeyOrAWrongTypeRejectsTheWholeChange) {
  for (const nlohmann::json& bad : {nlohmann::json{{"preview_fps", 2}, {"nope", 1}}, nlohmann::json{{"preview_fps", 2}, {"jpeg_quality", 70.5}},
                                    nlohmann::json{{"preview_fps", "fast"}}}) {
    try {
      apply_settings(nlohmann::json::object(), bad);
      ADD_FAILURE() << bad.dump();
    } catch (const ApiError& e) {
      EXPECT_EQ(e.status, 422);
      EXPECT_FALSE(e.field.empty());
    }
  }
}

}  // namespace
}  // namespace touchshell::web
