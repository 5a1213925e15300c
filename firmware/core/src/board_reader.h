#pragma once
// The board file's reader, shared by the parts of its parser (board.cpp, board_sim.cpp):
// every problem of a document collected against its field, unknown fields reported with the
// nearest known name. Private to firmware/core.

#include <fmt/format.h>

#include <charconv>
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "touchshell/core/board.h"

namespace touchshell::board_file {

using nlohmann::json;


// A value as it appears in the file, shortened for messages.
inline std::string shown(const json& value) {
  std::string text = value.dump();
  if (text.size() > 48) text = text.substr(0, 45) + "...";
  return text;
}

inline size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diagonal = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] != b[j - 1] ? 1 : 0)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

// Collects every problem of a document, each tied to its field.
class Problems {
 public:
  explicit Problems(std::string file) : file_(std::move(file)) {}
  void add(const std::string& field, const std::string& message) {
    lines_.push_back(field.empty() ? fmt::format("{}: {}", file_, message)
                                   : fmt::format("{}: {}: {}", file_, field, message));
  }
  bool empty() const { return lines_.empty(); }
  std::string joined() const {
    std::string out;
    for (const auto& line : lines_) out += (out.empty() ? "" : "\n") + line;
    return out;
  }

 private:
  std::string file_;
  std::vector<std::string> lines_;
};

// Reads the fields of one JSON object, reporting missing, mistyped, out-of-range and unknown
// fields against their full path ("cameras[2].fps").
class ObjectReader {
 public:
  ObjectReader(const json& value, std::string path, Problems& problems)
      : value_(value), path_(std::move(path)), problems_(problems) {
    if (!value_.is_object()) {
      problems_.add(path_, fmt::format("expected an object {{...}}, got {}", shown(value_)));
      ok_ = false;
    }
  }
  ObjectReader(const ObjectReader&) = delete;
  ObjectReader& operator=(const ObjectReader&) = delete;
  ~ObjectReader() { report_unknown(); }

  bool ok() const { return ok_; }
  std::string field(std::string_view key) const {
    return path_.empty() ? std::string(key) : fmt::format("{}.{}", path_, key);
  }
  bool has(std::string_view key) {
    known_.emplace(key);
    return ok_ && value_.contains(key) && !value_.at(std::string(key)).is_null();
  }
  // The member, or null after reporting it missing (required) or quietly (optional).
  const json* member(std::string_view key, bool required, std::string_view expected) {
    if (has(key)) return &value_.at(std::string(key));
    if (required && ok_) problems_.add(field(key), fmt::format("missing; expected {}", expected));
    return nullptr;
  }
  void wrong(std::string_view key, std::string_view expected, const json& got) {
    problems_.add(field(key), fmt::format("expected {}, got {}", expected, shown(got)));
  }

  std::string string(std::string_view key, std::optional<std::string> fallback,
                     std::string_view expected = "a string") {
    const json* v = member(key, !fallback, expected);
    if (v == nullptr) return fallback.value_or("");
    if (!v->is_string()) {
      wrong(key, expected, *v);
      return fallback.value_or("");
    }
    return v->get<std::string>();
  }

  bool boolean(std::string_view key, bool fallback) {
    const json* v = member(key, false, "true or false");
    if (v == nullptr) return fallback;
    if (!v->is_boolean()) {
      wrong(key, "true or false", *v);
      return fallback;
    }
    return v->get<bool>();
  }

  double number(std::string_view key, std::optional<double> fallback, double min, double max,
                std::string_view what) {
    const std::string expected = fmt::format("{}, a number from {} to {}", what, min, max);
    const json* v = member(key, !fallback, expected);
    if (v == nullptr) return fallback.value_or(0.0);
    if (!v->is_number()) {
      wrong(key, expected, *v);
      return fallback.value_or(0.0);
    }
    const double d = v->get<double>();
    if (!(d >= min && d <= max)) {
      problems_.add(field(key), fmt::format("{} is out of range; expected {}", shown(*v), expected));
    }
    return d;
  }

  int integer(std::string_view key, std::optional<int> fallback, int min, int max,
              std::string_view what) {
    const std::string expected = fmt::format("{}, a whole number from {} to {}", what, min, max);
    const json* v = member(key, !fallback, expected);
    if (v == nullptr) return fallback.value_or(0);
    if (!v->is_number_integer()) {
      wrong(key, expected, *v);
      return fallback.value_or(0);
    }
    const auto i = v->get<int64_t>();
    if (i < min || i > max) {
      problems_.add(field(key), fmt::format("{} is out of range; expected {}", i, expected));
      return fallback.value_or(min);
    }
    return static_cast<int>(i);
  }

  // [a, b, ...] of exactly n numbers (or up to n when `up_to`).
  std::optional<std::vector<double>> numbers(std::string_view key, size_t n, bool required,
                                             std::string_view expected, bool up_to = false) {
    const json* v = member(key, required, expected);
    if (v == nullptr) return std::nullopt;
    const bool size_ok = v->is_array() && (up_to ? v->size() <= n : v->size() == n);
    if (!size_ok || !std::all_of(v->begin(), v->end(), [](const json& e) { return e.is_number(); })) {
      wrong(key, expected, *v);
      return std::nullopt;
    }
    std::vector<double> out;
    for (const auto& e : *v) out.push_back(e.get<double>());
    return out;
  }

  ImageSize size(std::string_view key, std::string_view what) {
    const std::string expected = fmt::format("[width, height] in {}", what);
    const json* v = member(key, true, expected);
    if (v == nullptr) return {};
    if (!v->is_array() || v->size() != 2 || !(*v)[0].is_number_integer() ||
        !(*v)[1].is_number_integer()) {
      wrong(key, expected, *v);
      return {};
    }
    const auto w = (*v)[0].get<int64_t>(), h = (*v)[1].get<int64_t>();
    if (w <= 0 || h <= 0 || w > 16384 || h > 16384) {
      problems_.add(field(key), fmt::format("{} is not a valid size; expected {} with each "
                                            "from 1 to 16384",
                                            shown(*v), expected));
      return {};
    }
    return {static_cast<int>(w), static_cast<int>(h)};
  }

  Eigen::Vector3d vec3(std::string_view key, std::optional<Eigen::Vector3d> fallback,
                       std::string_view what) {
    auto v = numbers(key, 3, !fallback, fmt::format("{} as [x, y, z]", what));
    if (!v) return fallback.value_or(Eigen::Vector3d::Zero());
    return {(*v)[0], (*v)[1], (*v)[2]};
  }

  Eigen::Vector2d vec2(std::string_view key, std::optional<Eigen::Vector2d> fallback,
                       std::string_view what) {
    auto v = numbers(key, 2, !fallback, fmt::format("{} as [x, y]", what));
    if (!v) return fallback.value_or(Eigen::Vector2d::Zero());
    return {(*v)[0], (*v)[1]};
  }

  template <class Enum>
  Enum choice(std::string_view key, std::optional<Enum> fallback,
              const std::vector<std::pair<std::string_view, Enum>>& options,
              std::string_view what) {
    std::string names;
    for (size_t i = 0; i < options.size(); ++i) {
      names += (i == 0 ? "" : i + 1 == options.size() ? " or " : ", ");
      names += options[i].first;
    }
    const std::string expected = fmt::format("a {}: {}", what, names);
    const json* v = member(key, !fallback, expected);
    if (v == nullptr) return fallback.value_or(options.front().second);
    if (!v->is_string()) {
      wrong(key, expected, *v);
      return fallback.value_or(options.front().second);
    }
    const std::string name = v->get<std::string>();
    for (const auto& [option, value] : options) {
      if (option == name) return value;
    }
    problems_.add(field(key), fmt::format("unknown {} \"{}\" (use {})", what, name, names));
    return fallback.value_or(options.front().second);
  }

  // The array member, or an empty array when missing and not required.
  const json& array(std::string_view key, bool required, std::string_view expected) {
    static const json kEmpty = json::array();
    const json* v = member(key, required, expected);
    if (v == nullptr) return kEmpty;
    if (!v->is_array()) {
      wrong(key, expected, *v);
      return kEmpty;
    }
    return *v;
  }

 private:
  void report_unknown() {
    if (!ok_) return;
    for (const auto& [key, unused] : value_.items()) {
      if (known_.count(key) != 0) continue;
      std::string best;
      size_t best_distance = 3;  // suggest only close matches
      for (const auto& candidate : known_) {
        const size_t d = edit_distance(key, candidate);
        if (d < best_distance) {
          best_distance = d;
          best = candidate;
        }
      }
      problems_.add(field(key), best.empty() ? std::string("unknown field")
                                             : fmt::format("unknown field (did you mean '{}'?)", best));
    }
  }

  const json& value_;
  std::string path_;
  Problems& problems_;
  std::set<std::string, std::less<>> known_;
  bool ok_ = true;
};

// The N of a role like ir_filter_N; SIZE_MAX when it does not fit.
inline size_t index_of(const std::string& digits) {
  size_t value = 0;
  const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), value);
  return ec == std::errc() && end == digits.data() + digits.size() ? value : SIZE_MAX;
}

inline std::string item(std::string_view array, size_t index) {
  return fmt::format("{}[{}]", array, index);
}

// Each entry of the board's list `array` (found as `list`) read by read(reader, index,
// config) into a Config; an entry that is not an object is named in the problems and keeps
// the defaults, so the list keeps its length and order.
template <class Config, class Read>
std::vector<Config> read_each(const json& list, std::string_view array, Problems& problems, Read&& read) {
  std::vector<Config> configs;
  configs.reserve(list.size());
  for (size_t i = 0; i < list.size(); ++i) {
    ObjectReader r(list[i], item(array, i), problems);
    Config config;
    if (r.ok()) read(r, i, config);
    configs.push_back(std::move(config));
  }
  return configs;
}

template <class Enum>
const char* name_of(Enum value, const std::vector<std::pair<std::string_view, Enum>>& options) {
  for (const auto& [name, v] : options) {
    if (v == value) return name.data();
  }
  return "?";
}

inline std::filesystem::path resolve(const std::filesystem::path& base_dir, const std::string& p) {
  const std::filesystem::path path(p);
  return path.is_absolute() ? path : (base_dir / path).lexically_normal();
}

// A calibration board's fields (squares, square_mm, pattern, marker_mm, dictionary) in the
// object `r` reads, over `fallback` (board.cpp).
CheckerboardSpec read_calibration_target(ObjectReader& r, const CheckerboardSpec& fallback, Problems& problems);

// The sim section (board_sim.cpp).
SimShellConfig read_sim_shell(const json& value, const std::string& path, const std::filesystem::path& base_dir, Problems& problems);
SimConfig read_sim(const json& value, const Board& board, const std::filesystem::path& base_dir, Problems& problems);

}  // namespace touchshell::board_file
