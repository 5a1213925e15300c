#include "touchshell/core/log.h"

#include <fmt/format.h>
#include <spdlog/sinks/stdout_color_sinks.h>

#include <algorithm>
#include <cstdlib>
#include <map>
#include <memory>
#include <mutex>
#include <stdexcept>

namespace touchshell::log {
namespace {

constexpr std::string_view kCategories[] = {
    "core",     // generic core utilities
    "camera",   // camera model
    "mesh",     // mesh import and export
    "raycast",  // Embree scenes
    "board",    // board files
    "daemon",   // touchshelld life cycle
    "cli",      // the touchshell tool
    "devices",  // the device interfaces: camera control profiles
    "hw",       // real device backends (devices as a set)
    "v4l2",     // V4L2 capture
    "libcamera",  // libcamera capture (CSI cameras behind an ISP)
    "gpio",     // libgpiod lines
    "pwm",      // the camera trigger on a PWM channel
    "alsa",     // ALSA audio out
    "sim",      // simulated rig
    "calib",    // calibration
    "lut",      // the lookup table
    "sense",    // touch sensing
    "render",   // rendering
    "patient",  // scenario
    "store",    // storage
    "web",      // HTTP API
};

struct Registry {
  std::mutex mutex;
  std::map<std::string, std::shared_ptr<spdlog::logger>, std::less<>> loggers;
  std::map<std::string, spdlog::level::level_enum, std::less<>> levels;  // by category
  spdlog::level::level_enum default_level = spdlog::level::info;
  spdlog::sink_ptr sink = std::make_shared<spdlog::sinks::stderr_color_sink_mt>();
};

Registry& registry() {
  static Registry instance;
  return instance;
}

bool is_known(std::string_view name) {
  return std::find(std::begin(kCategories), std::end(kCategories), name) != std::end(kCategories);
}

spdlog::level::level_enum level_for(const Registry& r, std::string_view name) {
  auto it = r.levels.find(name);
  return it == r.levels.end() ? r.default_level : it->second;
}

std::string known_list() {
  std::string out;
  for (auto c : kCategories) {
    if (!out.empty()) out += ", ";
    out += c;
  }
  return out;
}

}  // namespace

std::span<const std::string_view> known_categories() { return kCategories; }

spdlog::logger& category(std::string_view name) {
  if (!is_known(name)) {
    throw std::logic_error(fmt::format("log: unknown category '{}' (add it to kCategories)", name));
  }
  Registry& r = registry();
  std::lock_guard lock(r.mutex);
  auto it = r.loggers.find(name);
  if (it == r.loggers.end()) {
    auto logger = std::make_shared<spdlog::logger>(std::string(name), r.sink);
    logger->set_pattern("%Y-%m-%d %H:%M:%S.%e %^%-5l%$ [%n] %v");
    logger->set_level(level_for(r, name));
    it = r.loggers.emplace(std::string(name), std::move(logger)).first;
  }
  return *it->second;
}

Result<std::vector<LevelSetting>> parse_level_spec(std::string_view spec) {
  std::vector<LevelSetting> settings;
  size_t start = 0;
  while (start <= spec.size()) {
    size_t end = spec.find(',', start);
    if (end == std::string_view::npos) end = spec.size();
    std::string_view item = spec.substr(start, end - start);
    start = end + 1;
    if (item.empty()) {
      if (end == spec.size()) break;
      continue;
    }
    LevelSetting setting;
    std::string_view level_name = item;
    if (auto colon = item.find(':'); colon != std::string_view::npos) {
      setting.category = std::string(item.substr(0, colon));
      level_name = item.substr(colon + 1);
      if (!is_known(setting.category)) {
        return make_error(fmt::format("log level spec '{}': unknown category '{}' (known: {})",
                                      spec, setting.category, known_list()));
      }
    }
    auto level = spdlog::level::from_str(std::string(level_name));
    // from_str maps anything unknown to "off"; only accept "off" when it was asked for.
    if (level == spdlog::level::off && level_name != "off") {
      return make_error(fmt::format(
          "log level spec '{}': unknown level '{}' (use trace, debug, info, warn, error, "
          "critical or off)",
          spec, level_name));
    }
    setting.level = level;
    settings.push_back(std::move(setting));
  }
  return settings;
}

Status apply_level_spec(std::string_view spec) {
  auto parsed = parse_level_spec(spec);
  if (!parsed) return parsed.error();
  Registry& r = registry();
  std::lock_guard lock(r.mutex);
  for (const auto& setting : *parsed) {
    if (setting.category.empty()) {
      r.default_level = setting.level;
      r.levels.clear();
    } else {
      r.levels[setting.category] = setting.level;
    }
  }
  for (auto& [name, logger] : r.loggers) logger->set_level(level_for(r, name));
  return {};
}

Status configure(std::string_view spec) {
  if (const char* env = std::getenv("TOUCHSHELL_LOG"); env != nullptr && *env != '\0') {
    if (auto status = apply_level_spec(env); !status) {
      return make_error("TOUCHSHELL_LOG: " + status.error().message);
    }
  }
  if (!spec.empty()) {
    if (auto status = apply_level_spec(spec); !status) {
      return make_error("--log: " + status.error().message);
    }
  }
  return {};
}

}  // namespace touchshell::log
