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

#include "board_reader.h"

namespace touchshell {

using namespace board_file;

namespace {

spdlog::logger& logger() {
  static spdlog::logger& l = log::category("board");
  return l;
}

const std::vector<std::pair<std::string_view, CameraBackend>> kCameraBackends = {
    {"sim", CameraBackend::sim},
    {"v4l2", CameraBackend::v4l2},
    {"libcamera", CameraBackend::libcamera},
    {"replay", CameraBackend::replay}};
const std::vector<std::pair<std::string_view, CameraTriggerBackend>> kTriggerBackends = {
    {"sim", CameraTriggerBackend::sim}, {"pwm", CameraTriggerBackend::pwm}};
const std::vector<std::pair<std::string_view, ProjectorBackend>> kProjectorBackends = {
    {"sim", ProjectorBackend::sim}, {"kms", ProjectorBackend::kms}, {"offscreen", ProjectorBackend::offscreen}};
const std::vector<std::pair<std::string_view, AudioBackend>> kAudioBackends = {
    {"none", AudioBackend::none}, {"wav", AudioBackend::wav}, {"alsa", AudioBackend::alsa}};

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
  const json& list = root.array("cameras", true, "a list of cameras");
  std::set<std::string> names;
  auto cameras = read_each<CameraConfig>(list, "cameras", problems, [&](ObjectReader& r, size_t i, CameraConfig& c) {
    read_name(r, c.name, fmt::format("cam{}", i), names, problems);
    c.backend = r.choice("backend", std::optional<CameraBackend>(), kCameraBackends, "camera backend");
    c.device = r.string("device", c.backend == CameraBackend::sim ? std::optional<std::string>("") : std::nullopt,
                        "a device: /dev/videoN, a libcamera id or a replay folder");
    c.resolution = r.size("resolution", "pixels");
    c.fps = r.number("fps", std::nullopt, 1, 1000, "frames per second");
    c.controls = read_profiles(r, problems);
    c.external_trigger = r.choice("trigger", std::optional<bool>(false), {{"free_running", false}, {"external", true}}, "camera trigger");
  });
  if (list.empty()) problems.add("cameras", "a board needs at least one camera");
  return cameras;
}

// The camera_trigger object, and what it must agree with: the cameras it triggers, at one
// rate its pulse fits in, and a sim pulse on a sim board only.
std::optional<CameraTriggerConfig> read_camera_trigger(ObjectReader& root, const std::vector<CameraConfig>& cameras, bool simulated,
                                                       Problems& problems) {
  const bool wanted = std::any_of(cameras.begin(), cameras.end(), [](const CameraConfig& c) { return c.external_trigger; });
  const json* value = root.member("camera_trigger", false, "the pulse that triggers the cameras");
  if (value == nullptr) {
    if (wanted) problems.add("camera_trigger", "a camera has \"trigger\": \"external\", but the board has no camera_trigger to pulse it");
    return std::nullopt;
  }
  ObjectReader r(*value, "camera_trigger", problems);
  if (!r.ok()) return std::nullopt;
  CameraTriggerConfig t;
  t.backend = r.choice("backend", std::optional<CameraTriggerBackend>(), kTriggerBackends, "camera trigger backend");
  t.chip = r.string("chip", t.backend == CameraTriggerBackend::pwm ? std::nullopt : std::optional<std::string>(""),
                    "a PWM chip: pwmchipN or /sys/class/pwm/pwmchipN");
  t.channel = r.integer("channel", 0, 0, 1023, "the PWM chip's channel");
  t.pulse_us = r.number("pulse_us", t.pulse_us, 1, 1'000'000, "the pulse's width in microseconds");
  if (t.backend == CameraTriggerBackend::sim && !simulated) problems.add(r.field("backend"), "\"sim\" needs a sim board");
  if (!wanted) problems.add("camera_trigger", "no camera has \"trigger\": \"external\"; the pulse would trigger nothing");
  std::optional<double> fps;
  for (size_t i = 0; i < cameras.size(); ++i) {
    if (!cameras[i].external_trigger) continue;
    if (cameras[i].backend == CameraBackend::replay) {
      problems.add(item("cameras", i) + ".trigger", "a replay camera plays its recorded times; it cannot be triggered");
    } else if ((cameras[i].backend == CameraBackend::sim) != (t.backend == CameraTriggerBackend::sim)) {
      problems.add(item("cameras", i) + ".trigger", fmt::format("a {} camera cannot see a {} camera_trigger's pulse", to_string(cameras[i].backend),
                                                                to_string(t.backend)));
    }
    if (!fps) {
      fps = cameras[i].fps;
    } else if (cameras[i].fps != *fps) {
      problems.add(item("cameras", i) + ".fps",
                   fmt::format("{} fps, but the cameras on camera_trigger run at {}: one pulse triggers them all", cameras[i].fps, *fps));
    }
  }
  if (fps && t.pulse_us * 1e-6 * *fps >= 1) {
    problems.add(r.field("pulse_us"), fmt::format("{} us does not fit in a frame period at {} fps", t.pulse_us, *fps));
  }
  return t;
}

std::vector<ProjectorConfig> read_projectors(ObjectReader& root, Problems& problems) {
  const json& list = root.array("projectors", true, "a list of projectors");
  std::set<std::string> names;
  auto projectors = read_each<ProjectorConfig>(list, "projectors", problems, [&](ObjectReader& r, size_t i, ProjectorConfig& p) {
    read_name(r, p.name, fmt::format("proj{}", i), names, problems);
    p.backend = r.choice("backend", std::optional<ProjectorBackend>(), kProjectorBackends, "projector backend");
    p.device = r.string("device", p.backend == ProjectorBackend::kms ? std::optional<std::string>("/dev/dri/card0") : std::optional<std::string>(""));
    p.connector = r.string("connector", std::string());
    p.resolution = r.size("resolution", "pixels");
    p.refresh_hz = r.number("refresh_hz", 60.0, 1, 1000, "refresh rate in Hz");
  });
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
const char* to_string(CameraTriggerBackend backend) { return name_of(backend, kTriggerBackends); }

double Board::camera_trigger_hz() const {
  for (const CameraConfig& c : cameras) {
    if (c.external_trigger) return c.fps;
  }
  return 0;
}
const char* to_string(AudioBackend backend) { return name_of(backend, kAudioBackends); }

const GpioLineConfig* Board::gpio_line(std::string_view role) const {
  for (const auto& line : gpio) {
    if (line.role == role) return &line;
  }
  return nullptr;
}

namespace board_file {
CheckerboardSpec read_calibration_target(ObjectReader& r, const CheckerboardSpec& fallback, Problems& problems) {
  CheckerboardSpec spec = fallback;
  const bool required = fallback.squares_x == 0;  // no default board: say which one
  if (auto squares = r.numbers("squares", 2, required, "[squares across, squares down], each 3 to 40")) {
    const auto sx = (*squares)[0], sy = (*squares)[1];
    if (sx != std::floor(sx) || sy != std::floor(sy) || sx < 3 || sy < 3 || sx > 40 || sy > 40) {
      problems.add(r.field("squares"), "expected whole numbers from 3 to 40");
    } else {
      spec.squares_x = static_cast<int>(sx);
      spec.squares_y = static_cast<int>(sy);
    }
  }
  spec.square_mm = r.number("square_mm", required ? std::nullopt : std::optional<double>(spec.square_mm), 1, 200, "square size in mm");
  const std::string pattern = r.string("pattern", std::string(to_string(spec.pattern)));
  if (auto p = board_pattern(pattern)) {
    spec.pattern = *p;
  } else {
    problems.add(r.field("pattern"), fmt::format("unknown pattern \"{}\" (use checkerboard or charuco)", pattern));
  }
  if (spec.charuco()) {
    spec.marker_mm = r.number("marker_mm", std::nullopt, 0.5, 200, "the side of a marker in mm, as printed");
    spec.dictionary = r.string("dictionary", std::string(kDefaultArucoDictionary));
    if (spec.marker_mm >= spec.square_mm) {
      problems.add(r.field("marker_mm"), fmt::format("{} mm: a marker must be smaller than its square ({} mm)", spec.marker_mm, spec.square_mm));
    } else if (auto status = check(spec); !status) {
      problems.add(r.field("dictionary"), status.error().message);
    }
  } else {
    for (const char* key : {"marker_mm", "dictionary"}) {
      if (r.has(key)) problems.add(r.field(key), "only for a ChArUco board (\"pattern\": \"charuco\")");
    }
  }
  return spec;
}
}  // namespace board_file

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
        if (w.has("tls")) board.web.tls = w.boolean("tls", true);
        static const std::regex kHostName(R"([A-Za-z0-9]([A-Za-z0-9-]*[A-Za-z0-9])?(\.[A-Za-z0-9]([A-Za-z0-9-]*[A-Za-z0-9])?)*)");
        const json& hosts = w.array("hosts", false, "a list of the box's host names");
        for (size_t i = 0; i < hosts.size(); ++i) {
          if (!hosts[i].is_string() || !std::regex_match(hosts[i].get<std::string>(), kHostName) || hosts[i].get<std::string>().size() > 253) {
            problems.add(item("web.hosts", i), "must be a host name (letters, digits, '-' and '.'), e.g. \"touchshell-3.local\"");
          } else {
            board.web.hosts.push_back(hosts[i].get<std::string>());
          }
        }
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
    board.camera_trigger = read_camera_trigger(root, board.cameras, simulated, problems);
    if (const json* target = root.member("calibration_target", false, "the board held up to calibrate the cameras")) {
      ObjectReader t(*target, "calibration_target", problems);
      if (t.ok()) board.calibration_target = read_calibration_target(t, CheckerboardSpec{}, problems);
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
