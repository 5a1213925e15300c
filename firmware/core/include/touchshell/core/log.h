#pragma once
// Logging: one category per module, with levels set at run time.
//
// A category is a named spdlog logger. Levels come from a spec such as
// "board:debug,raycast:trace" or "debug" (every category), given with --log or the
// TOUCHSHELL_LOG environment variable. Every category is listed in known_categories(),
// so that a misspelt name in a spec is an error rather than silently ignored.

#include <spdlog/spdlog.h>

#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "touchshell/core/result.h"

namespace touchshell::log {

// The categories, one per module. Add a module's category here when adding the module.
std::span<const std::string_view> known_categories();

// The logger of a category. Thread-safe. Throws std::logic_error for a name that is not in
// known_categories(): that is a programming error, not an input error.
spdlog::logger& category(std::string_view name);

struct LevelSetting {
  std::string category;  // empty: every category
  spdlog::level::level_enum level = spdlog::level::info;
};

// Parses "cat:level,cat:level" or "level". Pure; names the bad item in its error.
Result<std::vector<LevelSetting>> parse_level_spec(std::string_view spec);

// Applies a spec to every category, now and to those created later.
Status apply_level_spec(std::string_view spec);

// Applies TOUCHSHELL_LOG if set, then `spec` if not empty (the command line wins).
Status configure(std::string_view spec);

}  // namespace touchshell::log
