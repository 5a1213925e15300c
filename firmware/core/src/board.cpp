#include "touchshell/core/board.h"

#include <arpa/inet.h>
#include <Eigen/Geometry>
#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cstdint>
#include <cmath>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <sstream>

#include "touchshell/core/log.h"

namespace touchshell {
namespace {

using nlohmann::json;

spdlog::logger& logger() {
  static spdlog::logger& l = log::category("board");
  return l;
}

// A value as it appears in the file, shortened for messages.
std::string shown(const json& value) {
  std::string text = value.dump();
  if (text.size() > 48) text = text.substr(0, 45) + "...";
  return text;
}

size_t edit_distance(std::string_view a, std::string_view b) {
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
size_t index_of(const std::string& digits) {
  size_t value = 0;
  const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), value);
  return ec == std::errc() && end == digits.data() + digits.size() ? value : SIZE_MAX;
}

std::string item(std::string_view array, size_t index) {
  return fmt::format("{}[{}]", array, index);
}

const std::vector<std::pair<std::string_view, CameraBackend>> kCameraBackends = {
    {"sim", CameraBackend::sim},
    {"v4l2", CameraBackend::v4l2},
    {"libcamera", CameraBackend::libcamera},
    {"replay", CameraBackend::replay}};
const std::vector<std::pair<std::string_view, ProjectorBackend>> kProjectorBackends = {
    {"sim", ProjectorBackend::sim}, {"kms", ProjectorBackend::kms}, {"offscreen", ProjectorBackend::offscreen}};
const std::vector<std::pair<std::string_view, AudioBackend>> kAudioBackends = {
    {"none", AudioBackend::none}, {"wav", AudioBackend::wav}, {"alsa", AudioBackend::alsa}};
const std::vector<std::pair<std::string_view, ShellKind>> kShellKinds = {
    {"procedural_head", ShellKind::procedural_head},
    {"cartoon_head", ShellKind::cartoon_head},
    {"plane", ShellKind::plane},
    {"mesh", ShellKind::mesh}};

template <class Enum>
const char* name_of(Enum value, const std::vector<std::pair<std::string_view, Enum>>& options) {
  for (const auto& [name, v] : options) {
    if (v == value) return name.data();
  }
  return "?";
}

std::filesystem::path resolve(const std::filesystem::path& base_dir, const std::string& p) {
  const std::filesystem::path path(p);
  return path.is_absolute() ? path : (base_dir / path).lexically_normal();
}

void read_name(ObjectReader& r, std::string& name, const std::string& fallback,
               std::set<std::string>& seen, Problems& problems) {
  name = r.string("name", fallback);
  if (!seen.insert(name).second) {
    problems.add(r.field("name"), fmt::format("\"{}\" is used twice; names must be unique", name));
  }
}

std::optional<CameraControls> read_controls(ObjectReader& profiles, std::string_view mode, Problems& problems) {
  const json* value = profiles.member(mode, false, "a control profile");
  if (value == nullptr) return std::nullopt;
  ObjectReader r(*value, profiles.field(mode), problems);
  if (!r.ok()) return std::nullopt;
  CameraControls c;
  c.exposure_us = r.number("exposure_us", std::nullopt, 1, 10'000'000, "the exposure in microseconds");
  if (r.has("gain")) c.gain = r.number("gain", std::nullopt, 0, 1'000'000, "the analogue gain in the device's units");
  return c;
}

CameraProfiles read_profiles(ObjectReader& camera, Problems& problems) {
  CameraProfiles out;
  const json* value = camera.member("controls", false, "the camera's control profiles");
  if (value == nullptr) return out;
  ObjectReader r(*value, camera.field("controls"), problems);
  if (!r.ok()) return out;
  out.sensing = read_controls(r, "sensing", problems);
  out.scan = read_controls(r, "scan", problems);
  out.checkerboard = read_controls(r, "checkerboard", problems);
  return out;
}

std::vector<CameraConfig> read_cameras(ObjectReader& root, Problems& problems) {
  std::vector<CameraConfig> cameras;
  const json& list = root.array("cameras", true, "a list of cameras");
  std::set<std::string> names;
  for (size_t i = 0; i < list.size(); ++i) {
    ObjectReader r(list[i], item("cameras", i), problems);
    CameraConfig c;
    if (r.ok()) {
      read_name(r, c.name, fmt::format("cam{}", i), names, problems);
      c.backend = r.choice("backend", std::optional<CameraBackend>(), kCameraBackends, "camera backend");
      c.device = r.string("device", c.backend == CameraBackend::sim ? std::optional<std::string>("")
                                                                   : std::nullopt,
                          "a device: /dev/videoN, a libcamera id or a replay folder");
      c.resolution = r.size("resolution", "pixels");
      c.fps = r.number("fps", std::nullopt, 1, 1000, "frames per second");
      c.controls = read_profiles(r, problems);
    }
    cameras.push_back(std::move(c));
  }
  if (list.empty()) problems.add("cameras", "a board needs at least one camera");
  return cameras;
}

std::vector<ProjectorConfig> read_projectors(ObjectReader& root, Problems& problems) {
  std::vector<ProjectorConfig> projectors;
  const json& list = root.array("projectors", true, "a list of projectors");
  std::set<std::string> names;
  for (size_t i = 0; i < list.size(); ++i) {
    ObjectReader r(list[i], item("projectors", i), problems);
    ProjectorConfig p;
    if (r.ok()) {
      read_name(r, p.name, fmt::format("proj{}", i), names, problems);
      p.backend = r.choice("backend", std::optional<ProjectorBackend>(), kProjectorBackends,
                           "projector backend");
      p.device = r.string("device", p.backend == ProjectorBackend::kms
                                        ? std::optional<std::string>("/dev/dri/card0")
                                        : std::optional<std::string>(""));
      p.connector = r.string("connector", std::string());
      p.resolution = r.size("resolution", "pixels");
      p.refresh_hz = r.number("refresh_hz", 60.0, 1, 1000, "refresh rate in Hz");
    }
    projectors.push_back(std::move(p));
  }
  if (list.empty()) problems.add("projectors", "a board needs at least one projector");
  return projectors;
}

std::vector<GpioLineConfig> read_gpio(ObjectReader& root, size_t camera_count, Problems& problems) {
  static const std::regex kRole(R"((ir_illuminator|ir_filter)_(\d+)|recalibrate_button|status_led)");
  std::vector<GpioLineConfig> lines;
  const json& list = root.array("gpio", false, "a list of GPIO lines");
  std::map<std::string, size_t> roles;
  std::map<std::pair<std::string, int>, size_t> used;
  for (size_t i = 0; i < list.size(); ++i) {
    const std::string path = item("gpio", i);
    ObjectReader r(list[i], path, problems);
    GpioLineConfig g;
    if (r.ok()) {
      g.role = r.string("role", std::nullopt,
                        "a role: ir_illuminator_N, ir_filter_N, recalibrate_button or status_led");
      g.chip = r.string("chip", std::nullopt, "a GPIO chip: gpiochipN, /dev/gpiochipN or sim");
      g.line = r.integer("line", std::nullopt, 0, 1023, "the line offset on the chip");
      g.active_low = r.boolean("active_low", false);
      std::smatch match;
      if (!g.role.empty()) {
        if (!std::regex_match(g.role, match, kRole)) {
          problems.add(r.field("role"),
                       fmt::format("unknown role \"{}\" (use ir_illuminator_N, ir_filter_N, "
                                   "recalibrate_button or status_led)",
                                   g.role));
        } else if (match[1] == "ir_filter" && index_of(match[2].str()) >= camera_count) {
          problems.add(r.field("role"),
                       fmt::format("\"{}\" names camera {}, but the board has {} camera(s); "
                                   "ir_filter_N switches the filter of camera N",
                                   g.role, match[2].str(), camera_count));
        }
        if (auto [it, inserted] = roles.emplace(g.role, i); !inserted) {
          problems.add(r.field("role"),
                       fmt::format("\"{}\" is already the role of gpio[{}]", g.role, it->second));
        }
      }
      if (!g.chip.empty()) {
        if (auto [it, inserted] = used.emplace(std::pair(g.chip, g.line), i); !inserted) {
          problems.add(r.field("line"),
                       fmt::format("{} line {} is already used by gpio[{}] ({}); each line can "
                                   "have one role",
                                   g.chip, g.line, it->second, lines[it->second].role));
        }
      }
    }
    lines.push_back(std::move(g));
  }
  return lines;
}

SimLens read_lens(ObjectReader& r, ImageSize size) {
  SimLens lens;
  lens.focal_px = r.vec2("focal_px", std::nullopt, "focal lengths in pixels");
  lens.principal_point_px = r.vec2(
      "principal_point_px",
      Eigen::Vector2d((size.width - 1) / 2.0, (size.height - 1) / 2.0), "principal point in pixels");
  if (auto d = r.numbers("distortion", 5, false, "[k1, k2, p1, p2, k3] (OpenCV)", true)) {
    d->resize(5, 0.0);
    lens.distortion = {(*d)[0], (*d)[1], (*d)[2], (*d)[3], (*d)[4]};
  }
  return lens;
}

// `with_up`: cameras and projectors have an image whose up matters; lights do not.
SimPose read_pose(ObjectReader& r, Problems& problems, bool with_up = true) {
  SimPose pose;
  pose.position_mm = r.vec3("position_mm", std::nullopt, "position in mm");
  pose.look_at_mm = r.vec3("look_at_mm", std::nullopt, "the point looked at, in mm");
  if (with_up) pose.up = r.vec3("up", Eigen::Vector3d::UnitY(), "the up direction");
  const Eigen::Vector3d view = pose.look_at_mm - pose.position_mm;
  if (view.norm() < 1e-6) {
    problems.add(r.field("look_at_mm"), "must differ from position_mm");
  } else if (with_up && (pose.up.norm() < 1e-9 || view.normalized().cross(pose.up.normalized()).norm() < 1e-3)) {
    problems.add(r.field("up"), "must not be zero or parallel to the view direction");
  }
  return pose;
}

void check_focal(ObjectReader& r, const SimLens& lens, Problems& problems) {
  if (!(lens.focal_px.x() > 0 && lens.focal_px.y() > 0)) {
    problems.add(r.field("focal_px"), "focal lengths must be positive");
  }
}

SimShellConfig read_sim_shell(const json& value, const std::string& path, const std::filesystem::path& base_dir, Problems& problems) {
  SimShellConfig shell;
  ObjectReader s(value, path, problems);
  if (!s.ok()) return shell;
  shell.kind = s.choice("kind", std::optional<ShellKind>(ShellKind::procedural_head), kShellKinds, "shell kind");
  const std::string mesh =
      s.string("mesh", shell.kind == ShellKind::mesh ? std::nullopt : std::optional<std::string>(""), "a path to an .obj or .ply file");
  if (!mesh.empty()) {
    shell.mesh = resolve(base_dir, mesh);
    std::error_code ec;
    if (shell.kind != ShellKind::mesh) {
      problems.add(s.field("mesh"), "only used when kind is \"mesh\"");
    } else if (!std::filesystem::is_regular_file(shell.mesh, ec)) {
      problems.add(s.field("mesh"), fmt::format("no such file {}", shell.mesh.string()));
    }
  }
  shell.scale = s.number("scale", 1.0, 1e-6, 1e6, "mesh units to millimetres");
  shell.rotation_deg = s.vec3("rotation_deg", Eigen::Vector3d::Zero(), "rotation in degrees");
  shell.translation_mm = s.vec3("translation_mm", Eigen::Vector3d::Zero(), "translation in mm");
  if (s.has("cut_z_mm")) shell.cut_z_mm = s.number("cut_z_mm", std::nullopt, -1e4, 1e4, "the cut plane's z in mm");
  shell.subdivisions = s.integer("subdivisions", 0, 0, 4, "Loop subdivision levels (each multiplies the triangles by 4)");
  return shell;
}

// The "shells" list; without one, a single profile named after the board.
std::vector<ShellProfile> read_shells(ObjectReader& root, const Board& board, const std::filesystem::path& base_dir, Problems& problems) {
  std::vector<ShellProfile> shells;
  const json* list = root.member("shells", false, "the shells this box takes");
  if (list == nullptr) {
    shells.push_back({board.name, "", board.sim ? std::optional<SimShellConfig>(board.sim->shell) : std::nullopt});
    return shells;
  }
  if (!list->is_array() || list->empty()) {
    problems.add("shells", fmt::format("expected a list of at least one shell, got {}", shown(*list)));
    return shells;
  }
  std::set<std::string> names;
  for (size_t i = 0; i < list->size(); ++i) {
    ObjectReader r((*list)[i], item("shells", i), problems);
    if (!r.ok()) continue;
    ShellProfile profile;
    profile.name = r.string("name", std::nullopt, "the shell's name");
    if (!std::regex_match(profile.name, std::regex("[a-z0-9][a-z0-9_-]{0,31}"))) {
      problems.add(r.field("name"), fmt::format("\"{}\": expected 1-32 of a-z, 0-9, _ and -, starting with a letter or digit", profile.name));
    } else if (!names.insert(profile.name).second) {
      problems.add(r.field("name"), fmt::format("\"{}\" is there twice", profile.name));
    }
    profile.description = r.string("description", std::string());
    if (const json* sim_shell = r.member("sim_shell", false, "the rig's shell")) {
      if (!board.sim) {
        problems.add(r.field("sim_shell"), "only on sim boards");
      } else {
        profile.sim_shell = read_sim_shell(*sim_shell, r.field("sim_shell"), base_dir, problems);
      }
    } else if (board.sim) {
      profile.sim_shell = board.sim->shell;
    }
    shells.push_back(std::move(profile));
  }
  return shells;
}

SimConfig read_sim(const json& value, const Board& board, const std::filesystem::path& base_dir,
                   Problems& problems) {
  SimConfig sim;
  ObjectReader r(value, "sim", problems);
  if (!r.ok()) return sim;
  sim.seed = static_cast<uint64_t>(r.integer("seed", 1, 0, 2147483647, "random seed"));
  sim.cameras_through_v4l2 = r.boolean("cameras_through_v4l2", false);

  if (const json* shell = r.member("shell", false, "the shell")) sim.shell = read_sim_shell(*shell, "sim.shell", base_dir, problems);

  const json& cameras = r.array("cameras", true, "one entry per board camera");
  if (cameras.size() != board.cameras.size()) {
    problems.add("sim.cameras", fmt::format("has {} entries but the board has {} cameras; "
                                            "give one per camera, in the same order",
                                            cameras.size(), board.cameras.size()));
  }
  for (size_t i = 0; i < cameras.size(); ++i) {
    ObjectReader c(cameras[i], item("sim.cameras", i), problems);
    SimCameraConfig cam;
    if (c.ok()) {
      const ImageSize size = i < board.cameras.size() ? board.cameras[i].resolution : ImageSize{};
      cam.lens = read_lens(c, size);
      check_focal(c, cam.lens, problems);
      cam.pose = read_pose(c, problems);
      cam.vignetting = c.number("vignetting", cam.vignetting, 0, 1, "corner fall-off");
      cam.exposure_ms = c.number("exposure_ms", cam.exposure_ms, 0.01, 1000, "exposure in ms");
      cam.gain = c.number("gain", cam.gain, 0.01, 64, "analog gain");
    }
    sim.cameras.push_back(cam);
  }

  if (const json* projector = r.member("projector", true, "the simulated projector")) {
    ObjectReader p(*projector, "sim.projector", problems);
    if (p.ok()) {
      const ImageSize size = board.projectors.empty() ? ImageSize{} : board.projectors[0].resolution;
      sim.projector.lens = read_lens(p, size);
      check_focal(p, sim.projector.lens, problems);
      sim.projector.pose = read_pose(p, problems);
      sim.projector.gamma = p.number("gamma", sim.projector.gamma, 1, 4, "display gamma");
      sim.projector.black_level = p.number("black_level", sim.projector.black_level, 0, 0.5, "black level");
      sim.projector.blur_px = p.number("blur_px", sim.projector.blur_px, 0, 20, "lens blur sigma in px");
      sim.projector.latency_frames =
          p.integer("latency_frames", sim.projector.latency_frames, 1, 10, "display latency in frames");
    }
  }

  const json& lights = r.array("ir_illuminators", false, "a list of IR illuminators");
  for (size_t i = 0; i < lights.size(); ++i) {
    ObjectReader l(lights[i], item("sim.ir_illuminators", i), problems);
    SimIlluminatorConfig light;
    if (l.ok()) {
      light.pose = read_pose(l, problems, false);
      light.beam_deg = l.number("beam_deg", light.beam_deg, 1, 180, "beam width in degrees");
      light.power = l.number("power", light.power, 0, 100, "relative power");
      light.hot_spot = l.number("hot_spot", light.hot_spot, 0, 10, "relative hot-spot brightness");
    }
    sim.ir_illuminators.push_back(light);
  }

  if (const json* material = r.member("material", false, "the shell material")) {
    ObjectReader m(*material, "sim.material", problems);
    if (m.ok()) {
      auto& mat = sim.material;
      mat.transmittance = m.number("transmittance", mat.transmittance, 0, 1, "transmitted fraction");
      mat.scatter_mm = m.number("scatter_mm", mat.scatter_mm, 0, 50, "scatter blur sigma in mm");
      mat.background_distance_mm = m.number("background_distance_mm", mat.background_distance_mm,
                                            1, 1e5, "distance to the background in mm");
      mat.background_albedo = m.number("background_albedo", mat.background_albedo, 0, 1, "albedo");
    }
  }
  if (const json* noise = r.member("noise", false, "camera noise")) {
    ObjectReader n(*noise, "sim.noise", problems);
    if (n.ok()) {
      sim.noise.read_noise_dn = n.number("read_noise_dn", sim.noise.read_noise_dn, 0, 50, "read noise");
      sim.noise.shot_noise = n.number("shot_noise", sim.noise.shot_noise, 0, 1, "shot noise");
    }
  }
  if (const json* jig = r.member("jig", false, "the checkerboard jig")) {
    ObjectReader j(*jig, "sim.jig", problems);
    if (j.ok()) {
      if (auto squares = j.numbers("squares", 2, false, "[squares across, squares down], each 3 to 40")) {
        const auto sx = (*squares)[0], sy = (*squares)[1];
        if (sx != std::floor(sx) || sy != std::floor(sy) || sx < 3 || sy < 3 || sx > 40 || sy > 40) {
          problems.add(j.field("squares"), "expected whole numbers from 3 to 40");
        } else {
          sim.jig.squares_x = static_cast<int>(sx);
          sim.jig.squares_y = static_cast<int>(sy);
        }
      }
      sim.jig.square_mm = j.number("square_mm", sim.jig.square_mm, 1, 200, "square size in mm");
      sim.jig.views = j.integer("views", sim.jig.views, 1, 500, "number of board poses");
    }
  }
  return sim;
}

}  // namespace

const char* to_string(CameraBackend backend) { return name_of(backend, kCameraBackends); }

const char* to_string(CameraMode mode) {
  switch (mode) {
    case CameraMode::sensing: return "sensing";
    case CameraMode::scan: return "scan";
    case CameraMode::checkerboard: return "checkerboard";
  }
  return "?";
}

const std::optional<CameraControls>& CameraProfiles::of(CameraMode mode) const {
  switch (mode) {
    case CameraMode::scan: return scan;
    case CameraMode::checkerboard: return checkerboard;
    case CameraMode::sensing: break;
  }
  return sensing;
}
const char* to_string(ProjectorBackend backend) { return name_of(backend, kProjectorBackends); }
const char* to_string(AudioBackend backend) { return name_of(backend, kAudioBackends); }
const char* to_string(ShellKind kind) { return name_of(kind, kShellKinds); }

const GpioLineConfig* Board::gpio_line(std::string_view role) const {
  for (const auto& line : gpio) {
    if (line.role == role) return &line;
  }
  return nullptr;
}

Result<Board> parse_board(const json& document, const std::filesystem::path& source_file) {
  Problems problems(source_file.string());
  const std::filesystem::path base_dir = source_file.parent_path();
  Board board;
  board.source_file = source_file;
  {
    ObjectReader root(document, "", problems);
    if (!root.ok()) return make_error(problems.joined());

    const int format = root.integer("format", kBoardFormatVersion, 1, 1000, "board format version");
    if (format != kBoardFormatVersion) {
      problems.add("format", fmt::format("version {} is not supported by this build (it reads "
                                         "version {})",
                                         format, kBoardFormatVersion));
    }
    board.name = root.string("name", std::nullopt, "the board's name");
    board.description = root.string("description", std::string());
    board.cameras = read_cameras(root, problems);
    // A replay folder is a path like any other in the board: relative to its folder.
    for (auto& c : board.cameras) {
      if (c.backend == CameraBackend::replay && !c.device.empty()) c.device = resolve(base_dir, c.device).string();
    }
    board.projectors = read_projectors(root, problems);
    board.gpio = read_gpio(root, board.cameras.size(), problems);

    if (const json* audio = root.member("audio", false, "audio output")) {
      ObjectReader a(*audio, "audio", problems);
      if (a.ok()) {
        board.audio.backend = a.choice("backend", std::optional<AudioBackend>(), kAudioBackends,
                                       "audio backend");
        board.audio.device = a.string("device", std::string());
        if (board.audio.backend == AudioBackend::wav && !board.audio.device.empty()) {
          board.audio.device = resolve(base_dir, board.audio.device).string();
        }
      }
    }
    if (const json* web = root.member("web", false, "the web panel's address")) {
      ObjectReader w(*web, "web", problems);
      if (w.ok()) {
        board.web.bind = w.string("bind", board.web.bind, "an IPv4 or IPv6 address");
        unsigned char buffer[16];
        if (inet_pton(AF_INET, board.web.bind.c_str(), buffer) != 1 &&
            inet_pton(AF_INET6, board.web.bind.c_str(), buffer) != 1) {
          problems.add(w.field("bind"),
                       fmt::format("\"{}\" is not an IPv4 or IPv6 address (e.g. 127.0.0.1, "
                                   "0.0.0.0 or ::)",
                                   board.web.bind));
        }
        board.web.port = w.integer("port", board.web.port, 1, 65535, "TCP port");
      }
    }
    if (const json* tuio = root.member("tuio", false, "TUIO output")) {
      ObjectReader t(*tuio, "tuio", problems);
      if (t.ok()) {
        board.tuio.enabled = t.boolean("enabled", board.tuio.enabled);
        board.tuio.host = t.string("host", board.tuio.host, "a host name or address to send to");
        board.tuio.port = t.integer("port", board.tuio.port, 1, 65535, "UDP port");
        board.tuio.version = t.string("version", board.tuio.version, "\"1.1\" or \"2.0\"");
        if (board.tuio.version != "1.1" && board.tuio.version != "2.0") {
          problems.add(t.field("version"), fmt::format("\"{}\" is not a TUIO version this sends (use \"1.1\" or \"2.0\")", board.tuio.version));
        }
        if (board.tuio.host.empty()) problems.add(t.field("host"), "empty; expected a host name or address");
      }
    }
    if (const json* sensing = root.member("sensing", false, "sensing settings (docs/sensing.md)")) {
      if (!sensing->is_object()) {
        problems.add("sensing", fmt::format("expected an object of settings (docs/sensing.md), got {}", shown(*sensing)));
      } else {
        board.sensing_json = sensing->dump();
      }
    }
    {
      const json* storage = root.member("storage", true, "{\"directory\": PATH}");
      if (storage != nullptr) {
        ObjectReader s(*storage, "storage", problems);
        if (s.ok()) {
          board.storage.directory =
              resolve(base_dir, s.string("directory", std::nullopt, "a folder for calibrations "
                                                                    "and sessions"));
        }
      }
    }

    const bool simulated =
        std::any_of(board.cameras.begin(), board.cameras.end(),
                    [](const CameraConfig& c) { return c.backend == CameraBackend::sim; }) ||
        std::any_of(board.projectors.begin(), board.projectors.end(),
                    [](const ProjectorConfig& p) { return p.backend == ProjectorBackend::sim; });
    if (const json* sim = root.member("sim", simulated, "the simulated rig (any backend is sim)")) {
      if (!simulated) {
        problems.add("sim", "only allowed when a camera or projector uses the sim backend");
      } else {
        board.sim = read_sim(*sim, board, base_dir, problems);
      }
    }
    board.shells = read_shells(root, board, base_dir, problems);
    if (board.sim) {
      for (size_t i = 0; i < board.gpio.size(); ++i) {
        const std::string& role = board.gpio[i].role;
        if (role.rfind("ir_illuminator_", 0) == 0 &&
            index_of(role.substr(15)) >= board.sim->ir_illuminators.size()) {
          problems.add(fmt::format("gpio[{}].role", i),
                       fmt::format("\"{}\" names an IR illuminator, but sim.ir_illuminators has {}", role,
                                   board.sim->ir_illuminators.size()));
        }
      }
    }
    for (size_t i = 0; i < board.gpio.size(); ++i) {
      if (board.gpio[i].chip == "sim" && !simulated) {
        problems.add(fmt::format("gpio[{}].chip", i), "\"sim\" lines need a sim board");
      }
    }
  }  // the readers report unknown fields as they close
  if (!problems.empty()) return make_error(problems.joined());
  logger().debug("{}: board '{}' is valid", source_file.string(), board.name);
  return board;
}

Result<Board> board_with_shell(const Board& board, const std::string& name) {
  for (const ShellProfile& shell : board.shells) {
    if (shell.name != name) continue;
    Board mounted = board;
    if (mounted.sim && shell.sim_shell) mounted.sim->shell = *shell.sim_shell;
    return mounted;
  }
  std::string known;
  for (const ShellProfile& shell : board.shells) known += (known.empty() ? "" : ", ") + shell.name;
  return make_error(fmt::format("{}: no shell '{}' (this board's shells: {})", board.source_file.string(), name, known));
}

Result<Board> load_board(const std::filesystem::path& path) {
  std::error_code ec;
  std::filesystem::path file = path;
  if (std::filesystem::is_directory(path, ec)) {
    file = path / "board.json";
    if (!std::filesystem::exists(file, ec)) {
      return make_error(fmt::format("{}: this folder has no board.json", path.string()));
    }
  }
  if (!std::filesystem::exists(file, ec)) {
    return make_error(fmt::format("{}: no such board file", file.string()));
  }
  std::ifstream in(file, std::ios::binary);
  std::stringstream text;
  if (in) text << in.rdbuf();
  if (!in || in.bad() || std::filesystem::is_directory(file, ec)) {
    return make_error(fmt::format("{}: cannot read the board file: {}", file.string(),
                                  std::filesystem::is_directory(file, ec) ? "it is a folder"
                                                                          : std::strerror(errno)));
  }
  const std::string content = text.str();
  json document;
  try {
    document = json::parse(content);
  } catch (const json::parse_error& e) {
    // nlohmann gives a byte offset; people look for a line and column.
    const size_t offset = std::min<size_t>(e.byte == 0 ? 0 : e.byte - 1, content.size());
    const size_t line = 1 + static_cast<size_t>(std::count(content.begin(), content.begin() + offset, '\n'));
    const size_t line_start = content.rfind('\n', offset == 0 ? 0 : offset - 1);
    const size_t column = offset - (line_start == std::string::npos ? 0 : line_start + 1) + 1;
    std::string reason = e.what();
    if (auto pos = reason.find("syntax error"); pos != std::string::npos) reason = reason.substr(pos);
    return make_error(fmt::format("{}:{}:{}: invalid JSON: {}", file.string(), line, column, reason));
  }
  return parse_board(document, file);
}

}  // namespace touchshell
