#include "touchshell/core/calibration_target.h"

#include <fmt/format.h>

namespace touchshell {

const char* to_string(BoardPattern pattern) { return pattern == BoardPattern::charuco ? "charuco" : "checkerboard"; }

std::optional<BoardPattern> board_pattern(std::string_view name) {
  if (name == "checkerboard") return BoardPattern::checkerboard;
  if (name == "charuco") return BoardPattern::charuco;
  return std::nullopt;
}

const std::vector<ArucoDictionary>& aruco_dictionaries() {
  static const std::vector<ArucoDictionary> kDictionaries = {
      {"DICT_4X4_50", 0, 50},          {"DICT_4X4_100", 1, 100},         {"DICT_4X4_250", 2, 250},
      {"DICT_4X4_1000", 3, 1000},      {"DICT_5X5_50", 4, 50},           {"DICT_5X5_100", 5, 100},
      {"DICT_5X5_250", 6, 250},        {"DICT_5X5_1000", 7, 1000},       {"DICT_6X6_50", 8, 50},
      {"DICT_6X6_100", 9, 100},        {"DICT_6X6_250", 10, 250},        {"DICT_6X6_1000", 11, 1000},
      {"DICT_7X7_50", 12, 50},         {"DICT_7X7_100", 13, 100},        {"DICT_7X7_250", 14, 250},
      {"DICT_7X7_1000", 15, 1000},     {"DICT_ARUCO_ORIGINAL", 16, 1024}, {"DICT_APRILTAG_16h5", 17, 30},
      {"DICT_APRILTAG_25h9", 18, 35},  {"DICT_APRILTAG_36h10", 19, 2320}, {"DICT_APRILTAG_36h11", 20, 587}};
  return kDictionaries;
}

const ArucoDictionary* aruco_dictionary(std::string_view name) {
  for (const auto& d : aruco_dictionaries()) {
    if (d.name == name) return &d;
  }
  return nullptr;
}

int charuco_marker_count(const CheckerboardSpec& spec) { return spec.squares_x * spec.squares_y / 2; }

Status check(const CheckerboardSpec& spec) {
  if (spec.squares_x < 3 || spec.squares_y < 3 || !(spec.square_mm > 0)) {
    return make_error(fmt::format("{}: a board needs at least 3 x 3 squares of a positive size", describe(spec)));
  }
  if (!spec.charuco()) return {};
  if (!(spec.marker_mm > 0 && spec.marker_mm < spec.square_mm)) {
    return make_error(fmt::format("{}: a marker must be smaller than its square (marker {} mm, square {} mm)", describe(spec),
                                  spec.marker_mm, spec.square_mm));
  }
  const ArucoDictionary* d = aruco_dictionary(spec.dictionary);
  if (d == nullptr) {
    std::string names;
    for (const auto& known : aruco_dictionaries()) names += (names.empty() ? "" : ", ") + std::string(known.name);
    return make_error(fmt::format("{}: unknown ArUco dictionary \"{}\" (use one of {})", describe(spec), spec.dictionary, names));
  }
  if (charuco_marker_count(spec) > d->markers) {
    return make_error(fmt::format("{}: the board prints {} markers but {} holds {}; use a larger dictionary", describe(spec),
                                  charuco_marker_count(spec), d->name, d->markers));
  }
  return {};
}

std::string describe(const CheckerboardSpec& spec) {
  if (!spec.charuco()) return fmt::format("a {} x {} checkerboard of {} mm squares", spec.squares_x, spec.squares_y, spec.square_mm);
  return fmt::format("a {} x {} ChArUco board of {} mm squares, {} mm {} markers", spec.squares_x, spec.squares_y, spec.square_mm,
                     spec.marker_mm, spec.dictionary);
}

}  // namespace touchshell
