#pragma once
// What the web server asks of the running appliance. touchshelld implements it; its calls
// come from the server's threads, so every one is thread-safe, and every one that changes
// something checks the request against the appliance's state first and throws ApiError
// (409 when the state does not allow it) without changing anything.

#include <nlohmann/json.hpp>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace touchshell::web {

struct FingerPoint {
  double u = 0, v = 0;  // projector pixels
  double t_s = 0;       // from the first point
};

enum class Picture { projector, camera, calibration_live };  // the last: the live camera calibration's view

class Appliance {
 public:
  virtual ~Appliance() = default;
  // docs/api.md's GET /api/status. A snapshot: cheap, it may be called under load.
  virtual nlohmann::json status() = 0;
  virtual std::string shell() = 0;
  virtual bool simulated() = 0;

  // The patient. `request`: the findings' keys (validated by the appliance); returns them all.
  virtual nlohmann::json set_findings(const nlohmann::json& request) = 0;
  virtual nlohmann::json responses() = 0;  // {"actions": [...], "lines": [...], "commands": [...]}
  // Exactly one of `action`, `line` and `command` (an exam command) is non-empty (checked by
  // the caller).
  virtual void respond(const std::string& action, const std::string& line, const std::string& command) = 0;
  virtual std::optional<std::string> latest_speech_wav() = 0;
  // "Follow my finger": the patient's eyes to a projector pixel's surface point (u, v), or
  // back to rest (empty).
  virtual void look_at(std::optional<std::pair<double, double>> pro2) = 0;

  // The instructor's words: the patient says `text` as it says anything (409 when it cannot:
  // not training, unresponsive, mute).
  virtual void say(const std::string& text) = 0;

  // Cases (docs/cases.md). The library: {"cases": [{"id", "title", "goals", "patient",
  // "last_known_well_min", "steps"}], "problems": ["file: why", ...]}.
  virtual nlohmann::json cases() = 0;
  // `action`: "start" (case `id` at `speed` times real time, both checked by the caller but
  // for the id's existence), "pause", "resume", "next" or "end"; 409 when the state does not
  // allow it, 422 naming an unknown id. Returns case_state().
  virtual nlohmann::json case_control(const std::string& action, const std::string& id, double speed) = 0;
  // {"running": false, "last": ...} or the running case's clock, steps and notes.
  virtual nlohmann::json case_state() = 0;
  // The session training writes now (it cannot be deleted); nullopt when none.
  virtual std::optional<int64_t> running_session() = 0;

  // Calibration.
  // The scan, the projector and the table; the stored camera calibration is kept unless
  // `redo_cameras` (or none is stored). `live_cameras`: the cameras are calibrated first by
  // someone holding a checkerboard in front of them (the guided capture; implies
  // redo_cameras). 409 when it cannot start, saying why.
  virtual void start_calibration(bool redo_cameras, bool live_cameras) = 0;
  virtual nlohmann::json calibration_progress() = 0;
  // Makes calibration `id` the shell's active one (nullopt: the one active before), and
  // trains on it. Returns {"active": id}.
  virtual nlohmann::json activate_calibration(std::optional<int64_t> id) = 0;

  // The accuracy test.
  virtual void start_accuracy_test(int targets, double aim_noise_mm) = 0;
  virtual void stop_accuracy_test() = 0;
  virtual nlohmann::json accuracy_test() = 0;

  // The newest picture as JPEG, at most `preview_fps` new encodes a second; nullopt when
  // there is none (no such camera, nothing shown yet).
  virtual std::optional<std::string> jpeg(Picture picture, int index) = 0;

  // The sim finger (sim boards only): lands at the first point, follows the rest, lifts.
  virtual void sim_finger(const std::vector<FingerPoint>& points, bool hover) = 0;

  // The board's shells: {"mounted": name, "shells": [{"name", "description", "active_calibration"}]}.
  virtual nlohmann::json shells() = 0;
  // Mounts shell `name` (422 naming the field when the board has none of that name; 409 while
  // calibrating or testing): training stops, and resumes on that shell's calibration, or the
  // appliance says it needs one. Returns shells().
  virtual nlohmann::json mount_shell(const std::string& name) = 0;
  // The panel's settings changed (all of them, with defaults).
  virtual void settings_changed(const nlohmann::json& values) = 0;

  // The first password on a box on the network needs the setup code (WebServer::
  // setup_code()): whether the projector shows it now (not while it calibrates), and that
  // it was used (the projector shows the face again).
  virtual bool setup_code_shown() = 0;
  virtual void setup_code_used() = 0;
  // Whether someone held the box's button within the last minute while the first password
  // waited: that proves presence as the code does.
  virtual bool button_pressed_for_setup() = 0;
};

}  // namespace touchshell::web
