#pragma once
// The simulated rig's insides, shared by rig.cpp (the devices, the scene, building the rig)
// and rig_render.cpp (forming each camera's image). Private to firmware/sim.

#include <fmt/format.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <limits>
#include <map>
#include <mutex>
#include <numbers>
#include <optional>
#include <opencv2/imgproc.hpp>
#include <random>
#include <thread>

#include "touchshell/core/log.h"
#include "touchshell/core/ray_caster.h"
#include "touchshell/sim/camera_clock.h"
#include "touchshell/sim/shells.h"
#include "printed_board.h"
#include "splitmix.h"
#include "touchshell/sim/rig.h"

namespace touchshell::sim::detail {

inline spdlog::logger& logger() {
  static spdlog::logger& l = log::category("sim");
  return l;
}

// Photometry. Signals are in digital numbers (DN, of 255) at exposure 8 ms and gain 1; the
// constants set the brightness of a reference case, and everything else follows from
// geometry (cosines, inverse squares) and the board's parameters.
constexpr float kVisibleWhiteDn = 210;     // full white, face-on, 400 mm from the projector
constexpr double kProjectorReferenceMm = 400;
constexpr float kIrBackgroundDn = 30;      // one illuminator's back-scatter, on axis, 250 mm away
constexpr double kIrReferenceMm = 250;
constexpr float kContactDn = 110;          // a bare finger in contact, lit like that reference
constexpr float kVisibleLeak = 0.02f;      // projector light through the IR-pass filter
constexpr float kJigWhiteDn = 200;         // the checkerboard's white under bench light
constexpr double kCameraBlurPx = 0.6;      // sigma of the camera lens's blur
constexpr double kReferenceExposureMs = 8;
constexpr float kNoPixel = -1e5f;          // remap coordinate that samples nothing

// How a finger or palm returns IR through the shell (an empirical model, documented in
// docs/simulator.md): a Gaussian spot whose width grows with the height above the shell and
// whose flux is conserved, times an optical-coupling gain when skin touches the shell.
struct ActorOptics {
  double sigma0_mm;    // spot width in contact
  double albedo;       // IR reflectance relative to bare skin
};
inline ActorOptics optics_of(ActorKind kind, bool glove) {
  ActorOptics o = kind == ActorKind::palm ? ActorOptics{22.0, 0.5} : ActorOptics{3.5, 1.0};
  if (glove) o.albedo *= 0.45;
  return o;
}
constexpr double kSpreadPerMm = 0.6;   // growth of the spot's sigma per mm of height
constexpr double kCouplingGain = 0.6;  // extra brightness of skin touching the shell
constexpr double kCouplingMm = 0.7;    // how fast that gain fades with height

struct Illuminator {
  Eigen::Vector3d position;
  Eigen::Vector3d axis;  // unit
  double sigma_rad = 0, hot_sigma_rad = 0, power = 1, hot_spot = 0;
};

// Relative irradiance of the shell at x (normal n) from one illuminator: 1 on axis, face-on,
// at the reference distance, without the hot spot.
inline double ir_irradiance(const Illuminator& l, const Eigen::Vector3d& x, const Eigen::Vector3d& n) {
  const Eigen::Vector3d v = x - l.position;
  const double d = v.norm();
  const Eigen::Vector3d dir = v / d;
  const double angle = std::acos(std::clamp(l.axis.dot(dir), -1.0, 1.0));
  const double beam = std::exp(-0.5 * std::pow(angle / l.sigma_rad, 2)) +
                      l.hot_spot * std::exp(-0.5 * std::pow(angle / l.hot_sigma_rad, 2));
  const double d_ref = kIrReferenceMm / d;
  return l.power * beam * std::abs(n.dot(dir)) * d_ref * d_ref;
}

// Inverse of erf: Winitzki's approximation (a = 0.147), then Newton's method. Neither the
// C++ library nor OpenCV has it.
inline double inverse_erf(double y) {
  constexpr double a = 0.147;
  const double w = -std::log((1 - y) * (1 + y));
  const double t = 2 / (std::numbers::pi * a) - w / 2;
  double x = std::copysign(std::sqrt(std::sqrt(t * t + w / a) - t), y);
  for (int i = 0; i < 4; ++i) {
    x -= (std::erf(x) - y) / (2 / std::sqrt(std::numbers::pi) * std::exp(-x * x));
  }
  return x;
}


class RigImpl;

class SimJig final : public CheckerboardJig {
 public:
  SimJig(Rig& rig, CheckerboardSpec spec, int poses) : rig_(rig), spec_(spec), poses_(poses) {}
  CheckerboardSpec spec() const override { return spec_; }
  int pose_count() const override { return poses_; }
  Status present(int index) override { return rig_.show_jig(index); }
  Status start_moving() override { return rig_.move_jig_by_hand(); }
  Status remove() override { return rig_.show_jig(std::nullopt); }

 private:
  Rig& rig_;
  CheckerboardSpec spec_;
  int poses_;
};

// The board's camera_trigger on a sim board: a pulse train from the frame boundary after
// start() on, at its rate. Triggered sim cameras expose on its pulses; no thread toggles
// anything, so a stepped clock stays exact.
class SimTrigger final : public CameraTrigger {
 public:
  explicit SimTrigger(Clock& clock) : clock_(clock) {}
  const std::string& name() const override { return name_; }
  Status start(double hz, Nanoseconds pulse) override;
  void stop() override;
  bool running() const override { return train().has_value(); }

  struct Train {
    Nanoseconds first = 0, period = 0;  // the first pulse's rising edge, and the period
  };
  std::optional<Train> train() const;

 private:
  Clock& clock_;
  std::string name_ = "camera_trigger";
  mutable std::mutex mutex_;
  std::optional<Train> train_;
};

class SimCamera final : public CameraSource {
 public:
  SimCamera(RigImpl& rig, size_t index, std::string name, ImageSize size, double fps, SimCameraClock timing, bool triggered)
      : rig_(rig), index_(index), name_(std::move(name)), size_(size), fps_(fps), timing_(timing), triggered_(triggered) {}
  const std::string& name() const override { return name_; }
  ImageSize size() const override { return size_; }
  double fps() const override { return fps_; }
  Status start() override;
  void stop() override { started_ = false; }
  Result<Frame> next_frame() override;
  Result<CameraControls> set_controls(const CameraControls& controls) override;

 private:
  // A triggered camera's frames follow the train: t0 is its first pulse. Without a train it
  // waits as a real one does, and says so after a while.
  Status follow_trigger();

  RigImpl& rig_;
  size_t index_;
  std::string name_;
  ImageSize size_;
  double fps_;
  SimCameraClock timing_;
  bool triggered_;
  bool started_ = false;
  Nanoseconds t0_ = 0, started_at_ = 0;
  uint64_t sequence_ = 0;       // of the frame next, counted from t0
  uint64_t sequence_base_ = 0;  // added to it: sequences go on across trains
};

class SimProjector final : public ProjectorOutput {
 public:
  SimProjector(RigImpl& rig, std::string name, ImageSize size, double hz)
      : rig_(rig), name_(std::move(name)), size_(size), hz_(hz) {}
  const std::string& name() const override { return name_; }
  ImageSize size() const override { return size_; }
  double refresh_hz() const override { return hz_; }
  Status show(const cv::Mat& image) override;

 private:
  RigImpl& rig_;
  std::string name_;
  ImageSize size_;
  double hz_;
};

class SimGpio final : public GpioLine {
 public:
  explicit SimGpio(std::string role) : role_(std::move(role)) {}
  const std::string& role() const override { return role_; }
  Status set_active(bool active) override {
    active_ = active;
    return {};
  }
  Result<bool> is_active() const override { return active_.load(); }

 private:
  std::string role_;
  std::atomic<bool> active_{false};
};

// What each camera pixel sees, computed once.
struct CameraView {
  CameraTruth truth;
  double fps = 60;
  SimCameraConfig config;
  cv::Mat map_u, map_v;                // CV_32F: PRO2 of the point the pixel sees lit
  cv::Mat visible_gain;                // CV_32F: DN for full white there
  std::vector<cv::Mat> ir_background;  // CV_32F per illuminator: DN when it is on
  cv::Mat points;                      // CV_32FC3: the shell point seen (rig frame); NaN: none
  cv::Mat vignetting;                  // CV_32F
  cv::Mat corner_normalized;           // CV_32FC2, (w+1) x (h+1): normalized pixel corners
};

struct PlacedKey {
  Nanoseconds t = 0;
  Eigen::Vector3d point_rig;  // on the surface
  double height_mm = 0;
};

struct PlacedActor {
  Actor actor;
  std::vector<PlacedKey> keys;
};

// A picture the projector shows from a time on. The 8-bit picture is kept (2 MB at 1080p);
// its linear, blurred light (four times that, as floats) is made by the rig's lighter thread
// once it is shown (or by a camera that needs it first) and let go once newer pictures are
// lit. At the projector's 60 frames a second, keeping the
// light of every picture for as long as cameras may look back took about 500 MB.
class Displayed {
 public:
  Displayed(Nanoseconds from, cv::Mat grey) : from_(from), grey_(std::move(grey)) {}
  Nanoseconds from() const { return from_; }  // when its light reaches the shell
  // CV_32F linear light 0..1, blurred; projector size. Made once, under this picture's lock,
  // so that cameras asking together wait for one another.
  std::shared_ptr<const cv::Mat> light(const std::vector<float>& gamma_lut, double blur_px);
  bool lit() const { return lit_.load(); }
  void let_light_go();

 private:
  const Nanoseconds from_;
  const cv::Mat grey_;
  std::mutex mutex_;
  std::shared_ptr<const cv::Mat> light_;
  std::atomic<bool> lit_{false};
};

class RigImpl final : public Rig, public Truth {
 public:
  RigImpl(const Board& board, Clock& clock) : board_(board), sim_(*board.sim), clock_(clock) {}
  ~RigImpl() override;
  RigImpl(const RigImpl&) = delete;
  RigImpl& operator=(const RigImpl&) = delete;

  Status build();

  // Rig
  size_t camera_count() const override { return cameras_.size(); }
  CameraSource& camera(size_t index) override { return *cameras_.at(index); }
  std::vector<CameraSource*> camera_sources() override {
    std::vector<CameraSource*> out;
    for (const auto& c : cameras_) out.push_back(c.get());
    return out;
  }
  ProjectorOutput& projector() override { return *projector_; }
  GpioLine* gpio(std::string_view role) override {
    auto it = gpio_.find(role);
    return it == gpio_.end() ? nullptr : it->second.get();
  }
  std::vector<GpioLine*> gpio_lines() override {
    std::vector<GpioLine*> lines;
    for (const auto& g : board_.gpio) lines.push_back(gpio_.at(g.role).get());
    return lines;
  }
  Clock& clock() override { return clock_; }
  CameraTrigger* camera_trigger() override { return trigger_.get(); }
  Status set_scenario(const Scenario& scenario, Nanoseconds start) override;
  Status show_jig(std::optional<int> view) override;
  Status move_jig_by_hand() override;
  CheckerboardJig& checkerboard_jig() override { return *sim_jig_; }
  cv::Mat render(size_t index, Nanoseconds t, uint64_t sequence) const override;
  const Truth& truth() const override { return *this; }

  // Truth
  const std::vector<CameraTruth>& cameras() const override { return camera_truths_; }
  const ProjectorTruth& projector() const override { return projector_truth_; }
  const TriangleMesh& surface_rig() const override { return shell_; }
  std::vector<ActorTruth> actors_at(Nanoseconds t) const override;
  const JigTruth& jig() const override { return jig_; }
  std::optional<JigScriptState> jig_script_at(Nanoseconds t) const override;

  // For the devices.
  Status accept_image(const cv::Mat& image);
  // The projector's light on the shell at t (its picture's, made if no camera has yet); null
  // if nothing was shown by then.
  std::shared_ptr<const cv::Mat> projected_light(Nanoseconds t) const;
  // Lights the newest picture shown, on a thread of its own: pictures reach the shell a few
  // frames after they are shown, so a camera seldom waits, and neither the projector's
  // caller (the render loop) nor the capture threads pay for it.
  void light_pictures();
  // Lets the light of all but the newest kLitPictures lit pictures go. Under mutex_.
  void let_older_light_go() const;
  const SimTrigger* sim_trigger() const { return trigger_.get(); }
  // A camera's exposure and gain from now on (clamped to what the board's sim cameras
  // accept); returns what was set.
  CameraControls set_camera_controls(size_t index, const CameraControls& controls);
  Nanoseconds projector_period() const { return period_of(board_.projectors[0].refresh_hz); }

 private:
  // A copy, so that rendering never points into an actor list that set_scenario() replaces.
  struct ActorState {
    ActorKind kind;
    bool glove;
    Eigen::Vector3d contact, normal;
    double height;
  };
  std::optional<ActorState> state_of(const PlacedActor& a, Nanoseconds t) const;
  std::optional<RayHit> surface_along(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir) const;
  Result<Eigen::Vector3d> place(const Target& target, const std::string& where) const;
  void build_camera_view(CameraView& view) const;
  void add_actor(const CameraView& view, const ActorState& state, const std::vector<bool>& lights_on,
                 cv::Mat& signal) const;
  void render_jig(const CameraView& view, const Rigid3d& rig_from_board, cv::Mat& signal) const;
  std::vector<bool> lights_on() const;
  bool filter_in(size_t camera) const;

  Board board_;
  SimConfig sim_;
  Clock& clock_;
  TriangleMesh shell_;
  std::unique_ptr<RayCaster> caster_;
  double wall_z_ = 0;
  std::vector<Illuminator> illuminators_;
  std::vector<CameraTruth> camera_truths_;
  ProjectorTruth projector_truth_;
  Eigen::Vector3d projector_center_rig_;
  std::vector<CameraView> views_;
  // Each camera's exposure (ms) and gain now: the sim section's at start, then what the
  // camera's controls set (a capture thread renders while another sets them).
  struct LiveControls {
    std::atomic<double> exposure_ms{8.0}, gain{1.0};
  };
  std::deque<LiveControls> controls_;
  std::vector<std::unique_ptr<SimCamera>> cameras_;
  std::unique_ptr<SimProjector> projector_;
  std::unique_ptr<SimTrigger> trigger_;  // the board's camera_trigger; null: none
  std::map<std::string, std::unique_ptr<SimGpio>, std::less<>> gpio_;
  std::vector<const SimGpio*> illuminator_lines_;  // per illuminator; null: no line
  std::vector<const SimGpio*> filter_lines_;       // per camera; null: no line
  std::vector<float> normal_quantiles_;  // 65,536 quantiles of the standard normal
  std::vector<float> sigma_lut_;    // noise sigma by signal, 0.25 DN steps
  std::vector<float> gamma_lut_;    // 8-bit pattern value -> linear light
  double pattern_blur_px_ = 0;
  // How far back from the clock a camera may render: its frame period and delivery, with room
  // for a busy machine. The projector's pictures are kept that long.
  Nanoseconds projector_history_ = 0;
  static constexpr size_t kLitPictures = 3;  // pictures whose light is kept made
  JigTruth jig_;
  std::unique_ptr<PrintedBoard> printed_board_;
  std::unique_ptr<SimJig> sim_jig_;
  std::unique_ptr<JigScript> jig_script_;

  mutable std::mutex mutex_;  // guards what follows
  std::deque<std::shared_ptr<Displayed>> displayed_;  // oldest first
  std::shared_ptr<Displayed> to_light_;  // the newest picture, until light_pictures() takes it
  bool stopping_ = false;
  std::condition_variable picture_shown_;
  std::thread lighter_;  // light_pictures(); started at the first picture
  std::vector<PlacedActor> actors_;
  std::optional<int> jig_view_;
  std::optional<Nanoseconds> jig_script_start_;  // when the scripted person took the board
};

}  // namespace touchshell::sim::detail
