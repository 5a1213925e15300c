#pragma once
// Board descriptions: what hardware a box has, and on the simulated board, what the
// simulated rig looks like. The file format is documented in board/README.md; keep the two
// in step.

#include <nlohmann/json_fwd.hpp>

#include <Eigen/Core>
#include <filesystem>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "touchshell/core/calibration_target.h"
#include "touchshell/core/camera_model.h"
#include "touchshell/core/result.h"

namespace touchshell {

enum class CameraBackend { sim, v4l2, libcamera, replay };
enum class ProjectorBackend { sim, kms, offscreen };
enum class AudioBackend { none, wav, alsa };
enum class ShellKind { procedural_head, cartoon_head, plane, mesh };
enum class CameraTriggerBackend { sim, pwm };

const char* to_string(CameraBackend backend);
const char* to_string(ProjectorBackend backend);
const char* to_string(AudioBackend backend);
const char* to_string(ShellKind kind);
const char* to_string(CameraTriggerBackend backend);

// A camera's fixed exposure and gain for one mode, every auto mode off: real cameras ship
// with auto exposure, gain and white balance, which wreck structured-light decoding and
// background subtraction (DESIGN.md §6: never on auto).
struct CameraControls {
  double exposure_us = 0;
  // The sensor's analogue gain in the device's own units: a V4L2 driver's gain control (its
  // range is the driver's), a multiplier on a sim camera. nullopt: left as it is.
  std::optional<double> gain;
};

// The modes a camera runs in, each with its own profile; nullopt: the camera is left as the
// device has it.
enum class CameraMode { sensing, scan, checkerboard };
const char* to_string(CameraMode mode);
struct CameraProfiles {
  std::optional<CameraControls> sensing, scan, checkerboard;
  const std::optional<CameraControls>& of(CameraMode mode) const;
};

struct CameraConfig {
  std::string name;
  CameraBackend backend = CameraBackend::sim;
  std::string device;  // /dev/videoN, a libcamera id, or a replay folder; empty for sim
  ImageSize resolution;
  double fps = 60;
  CameraProfiles controls;
  // The camera exposes on the board's camera_trigger pulse ("trigger": "external"), not on
  // its own clock; its driver must be in external-trigger mode (board/README.md).
  bool external_trigger = false;
};

// The pulse that starts every externally triggered camera's exposure at the same moment,
// at their frame rate, while the devices are open. A PWM channel times it in hardware: a
// thread toggling a GPIO line would add its scheduling jitter to every period.
struct CameraTriggerConfig {
  CameraTriggerBackend backend = CameraTriggerBackend::sim;
  std::string chip;        // pwm: pwmchipN, or its folder (/sys/class/pwm/pwmchipN)
  int channel = 0;         // pwm: the chip's channel
  double pulse_us = 100;   // the pulse's width
};

struct ProjectorConfig {
  std::string name;
  ProjectorBackend backend = ProjectorBackend::sim;
  std::string device;     // kms: /dev/dri/cardN
  std::string connector;  // kms: e.g. HDMI-A-1; empty: the first connected one
  ImageSize resolution;
  double refresh_hz = 60;
};

struct GpioLineConfig {
  std::string role;  // ir_illuminator_N, ir_filter_N, recalibrate_button, status_led
  std::string chip;  // gpiochipN, /dev/gpiochipN, a chip label, or "sim"
  int line = 0;
  bool active_low = false;
};

struct AudioConfig {
  AudioBackend backend = AudioBackend::none;
  std::string device;  // alsa: PCM name; wav: folder for the files
};

struct WebConfig {
  std::string bind = "127.0.0.1";
  int port = 8080;
  // Names a DNS or mDNS gives the box, besides its host name: a request's Host must be one
  // of them, an IP address or localhost.
  std::vector<std::string> hosts;
  // HTTPS with the box's own certificate; unset: on unless `bind` is a loopback address.
  std::optional<bool> tls;
};

struct StorageConfig {
  std::filesystem::path directory;  // absolute, or resolved against the board's folder
};

// Where a simulated device sits, in the rig frame (millimetres): the shell's frame, +y up,
// the face looking toward +z.
struct SimPose {
  Eigen::Vector3d position_mm = Eigen::Vector3d::Zero();
  Eigen::Vector3d look_at_mm = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d up = Eigen::Vector3d::UnitY();
};

struct SimLens {
  Eigen::Vector2d focal_px = Eigen::Vector2d::Zero();
  // Empty in the file means the image centre.
  Eigen::Vector2d principal_point_px = Eigen::Vector2d::Zero();
  Distortion distortion;
};

struct SimCameraConfig {
  SimLens lens;
  SimPose pose;
  double vignetting = 0.3;  // relative fall-off of brightness at the image corners
  double exposure_ms = 8.0;
  double gain = 1.0;
};

struct SimProjectorConfig {
  SimLens lens;
  SimPose pose;
  double gamma = 2.2;
  double black_level = 0.02;  // fraction of white shown for a black pixel
  double blur_px = 0.8;       // sigma of the lens blur, projector pixels
  int latency_frames = 2;     // frames between show() and the light on the shell
};

struct SimIlluminatorConfig {
  SimPose pose;
  double beam_deg = 60;  // full width at half maximum
  double power = 1.0;    // relative
  double hot_spot = 0.4; // extra relative brightness at the beam's centre
};

struct SimShellConfig {
  ShellKind kind = ShellKind::procedural_head;
  std::filesystem::path mesh;  // kind == mesh: resolved against the board's folder
  double scale = 1.0;          // mesh units -> millimetres
  Eigen::Vector3d rotation_deg = Eigen::Vector3d::Zero();  // applied x, then y, then z
  Eigen::Vector3d translation_mm = Eigen::Vector3d::Zero();
  // Keep only triangles whose centroid lies in front of this plane (rig z, after the
  // transform): turns a closed head scan into a face shell open at the back. NaN: keep all.
  double cut_z_mm = std::numeric_limits<double>::quiet_NaN();
  // Loop subdivision levels applied to the mesh: a coarse, faceted model (Suzanne) made as a
  // real shell would be smooth, not creased at every facet.
  int subdivisions = 0;
  // kind == procedural_head: its face length, eye spacing, nose and mouth height drawn by this
  // seed (sim::FaceProportions::varied); 0: the default face.
  int face_seed = 0;
};

// The printed checkerboard of factory camera calibration, shown to the cameras with the
// shell removed.
struct SimJigConfig {
  CheckerboardSpec board{10, 7, 15.0};  // a checkerboard or a ChArUco board
  int views = 24;                       // board poses, generated from the seed
};

struct SimMaterialConfig {
  double transmittance = 0.6;   // fraction of light through the shell
  double scatter_mm = 1.5;      // sigma of the subsurface blur
  double background_distance_mm = 350;  // stray projector light lands on a wall this far
  double background_albedo = 0.3;
};

struct SimNoiseConfig {
  double read_noise_dn = 1.2;  // sigma, digital numbers of 255
  double shot_noise = 0.04;    // sigma of shot noise at full scale, relative (sqrt law)
};

// When the sim cameras capture and deliver their frames. Real cameras are not in step:
// free-running ones start at their own phase and their clocks drift apart, and each
// delivers after its own latency (USB transfer, an ISP). Triggered ones (a camera's
// "trigger": "external") expose at the board's camera_trigger pulse, within the sensor's
// trigger jitter. The defaults are cameras exactly in step.
struct SimCameraTiming {
  double phase_spread_ms = 0;     // free running: camera k of n exposes k/(n-1) of this after camera 0
  double drift_ppm = 0;           // free running: the cameras' rates run from -this to +this off the board's
  double trigger_jitter_us = 0;   // triggered: each exposure starts within +-this of the pulse
  double delivery_skew_ms = 0;    // camera k of n delivers k/(n-1) of this later than camera 0
  double delivery_jitter_ms = 0;  // and each frame up to this later again (uniform)
};

struct SimConfig {
  uint64_t seed = 1;
  SimShellConfig shell;
  std::vector<SimCameraConfig> cameras;  // one per board camera, same order
  SimProjectorConfig projector;
  std::vector<SimIlluminatorConfig> ir_illuminators;
  SimMaterialConfig material;
  SimNoiseConfig noise;
  SimCameraTiming camera_timing;
  SimJigConfig jig;
  // The sim cameras reached through the real V4L2 backend (firmware/hw's V4l2Camera) over
  // user-space V4L2 devices: a board that takes the hardware's capture path in tests
  // (board/sim-v4l2).
  bool cameras_through_v4l2 = false;
};

// Touches out over OSC/UDP as TUIO (docs/sensing.md).
struct TuioConfig {
  bool enabled = true;
  std::string host = "127.0.0.1";
  int port = 3333;
  std::string version = "1.1";  // "1.1" (/tuio/2Dcur and /tuio/3Dcur) or "2.0" (/tuio2/...)
};

// A shell that can be mounted on the box (a human head, a cartoon head, a plane), with its
// own calibrations in the store. On a sim board it also says which shell the rig holds.
struct ShellProfile {
  std::string name;  // the store's shell: calibrations, sessions
  std::string description;
  std::optional<SimShellConfig> sim_shell;  // sim boards: the rig's shell while it is mounted
};

struct Board {
  std::filesystem::path source_file;  // as given to load_board
  std::string name;
  std::string description;
  std::vector<CameraConfig> cameras;
  std::vector<ProjectorConfig> projectors;
  std::vector<GpioLineConfig> gpio;
  AudioConfig audio;
  WebConfig web;
  StorageConfig storage;
  TuioConfig tuio;
  // The "sensing" section as JSON text (empty when absent). It is an object; firmware/sense
  // reads and checks its settings (docs/sensing.md), which the core cannot see.
  std::string sensing_json;
  // The board a person holds in front of the cameras, or photographs, to calibrate them
  // (`calibrate cameras` without --squares uses it); a sim bench's jig holds its own board
  // (sim.jig), which the live capture uses instead.
  std::optional<CheckerboardSpec> calibration_target;
  std::optional<CameraTriggerConfig> camera_trigger;  // present when a camera is triggered externally
  std::optional<SimConfig> sim;  // present on sim boards (any camera or projector is sim)
  // The shells this box takes, the default first; a board without a "shells" list has one,
  // named after the board.
  std::vector<ShellProfile> shells;

  const GpioLineConfig* gpio_line(std::string_view role) const;
  // The rate camera_trigger pulses at: the externally triggered cameras' (one rate); 0
  // when none is.
  double camera_trigger_hz() const;
};

inline constexpr int kBoardFormatVersion = 1;

// Reads and validates `path`: a board.json, or a board folder that holds one. Every problem
// found is reported, one per line, as "<file>: <field>: <what is wrong>", for example
//   board/sim/board.json: cameras[2].resolution: expected [width, height], got "640x480"
Result<Board> load_board(const std::filesystem::path& path);

// The board with shell `name` mounted: on a sim board, the rig's shell is the profile's. The
// error names the shell and lists the board's. Pure.
Result<Board> board_with_shell(const Board& board, const std::string& name);

// Validates parsed JSON. Relative paths resolve against source_file's folder. Checks that
// referenced files (the shell mesh) exist; otherwise pure.
Result<Board> parse_board(const nlohmann::json& document, const std::filesystem::path& source_file);

}  // namespace touchshell
