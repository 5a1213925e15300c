#include "touchshell/sim/rig.h"

#include <fmt/format.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <deque>
#include <map>
#include <mutex>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <random>
#include <thread>

#include "touchshell/core/log.h"
#include "touchshell/core/ray_caster.h"
#include "touchshell/sim/camera_clock.h"
#include "touchshell/sim/shells.h"
#include "printed_board.h"

namespace touchshell::sim {
namespace {

spdlog::logger& logger() {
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
ActorOptics optics_of(ActorKind kind, bool glove) {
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
double ir_irradiance(const Illuminator& l, const Eigen::Vector3d& x, const Eigen::Vector3d& n) {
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
double inverse_erf(double y) {
  constexpr double a = 0.147;
  const double w = -std::log((1 - y) * (1 + y));
  const double t = 2 / (std::numbers::pi * a) - w / 2;
  double x = std::copysign(std::sqrt(std::sqrt(t * t + w / a) - t), y);
  for (int i = 0; i < 4; ++i) {
    x -= (std::erf(x) - y) / (2 / std::sqrt(std::numbers::pi) * std::exp(-x * x));
  }
  return x;
}

uint64_t splitmix64(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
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

class SimCamera final : public CameraSource {
 public:
  SimCamera(RigImpl& rig, size_t index, std::string name, ImageSize size, double fps, SimCameraClock timing)
      : rig_(rig), index_(index), name_(std::move(name)), size_(size), fps_(fps), timing_(timing) {}
  const std::string& name() const override { return name_; }
  ImageSize size() const override { return size_; }
  double fps() const override { return fps_; }
  Status start() override;
  void stop() override { started_ = false; }
  Result<Frame> next_frame() override;
  Result<CameraControls> set_controls(const CameraControls& controls) override;

 private:
  RigImpl& rig_;
  size_t index_;
  std::string name_;
  ImageSize size_;
  double fps_;
  SimCameraClock timing_;
  bool started_ = false;
  Nanoseconds t0_ = 0;
  uint64_t sequence_ = 0;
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

struct Displayed {
  Nanoseconds from = 0;  // when its light reaches the shell
  std::shared_ptr<const cv::Mat> light;  // CV_32F linear light 0..1, blurred; projector size
};

class RigImpl final : public Rig, public Truth {
 public:
  RigImpl(const Board& board, Clock& clock) : board_(board), sim_(*board.sim), clock_(clock) {}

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
  std::map<std::string, std::unique_ptr<SimGpio>, std::less<>> gpio_;
  std::vector<const SimGpio*> illuminator_lines_;  // per illuminator; null: no line
  std::vector<const SimGpio*> filter_lines_;       // per camera; null: no line
  std::vector<float> normal_quantiles_;  // 65,536 quantiles of the standard normal
  std::vector<float> sigma_lut_;    // noise sigma by signal, 0.25 DN steps
  std::vector<float> gamma_lut_;    // 8-bit pattern value -> linear light
  double pattern_blur_px_ = 0;
  JigTruth jig_;
  std::unique_ptr<PrintedBoard> printed_board_;
  std::unique_ptr<SimJig> sim_jig_;
  std::unique_ptr<JigScript> jig_script_;

  mutable std::mutex mutex_;  // guards what follows
  std::deque<Displayed> displayed_;
  std::vector<PlacedActor> actors_;
  std::optional<int> jig_view_;
  std::optional<Nanoseconds> jig_script_start_;  // when the scripted person took the board
};

Status SimCamera::start() {
  const Nanoseconds period = period_of(fps_);
  const Nanoseconds now = rig_.clock().now();
  t0_ = (now / period + 1) * period;  // the next frame boundary
  sequence_ = 0;
  started_ = true;
  return {};
}

Result<Frame> SimCamera::next_frame() {
  if (!started_) return make_error(fmt::format("camera {}: next_frame() before start()", name_));
  rig_.clock().sleep_until(timing_.arrival(sequence_, t0_));
  // A real camera keeps its own pace: frames the reader was too slow for are lost (a frame
  // whose successor has arrived too is gone from a driver's queue).
  const Nanoseconds now = rig_.clock().now();
  while (timing_.arrival(sequence_ + 1, t0_) <= now) ++sequence_;
  const Nanoseconds t = timing_.capture(sequence_, t0_);
  Frame frame;
  frame.sequence = sequence_++;
  frame.timestamp = t;
  frame.image = rig_.render(index_, t, frame.sequence);
  return frame;
}

Result<CameraControls> SimCamera::set_controls(const CameraControls& controls) { return rig_.set_camera_controls(index_, controls); }

CameraControls RigImpl::set_camera_controls(size_t index, const CameraControls& controls) {
  // The sim section's ranges (board/README.md): exposure 0.01-1000 ms, gain 0.01-64.
  LiveControls& c = controls_.at(index);
  c.exposure_ms = std::clamp(controls.exposure_us / 1000.0, 0.01, 1000.0);
  if (controls.gain) c.gain = std::clamp(*controls.gain, 0.01, 64.0);
  return {c.exposure_ms.load() * 1000.0, c.gain.load()};
}

Status SimProjector::show(const cv::Mat& image) {
  if (image.cols != size_.width || image.rows != size_.height) {
    return make_error(fmt::format("projector {}: image is {}x{}, expected {}x{}", name_, image.cols,
                                  image.rows, size_.width, size_.height));
  }
  if (image.type() != CV_8UC1 && image.type() != CV_8UC3) {
    return make_error(fmt::format("projector {}: expected an 8-bit grey or BGR image", name_));
  }
  return rig_.accept_image(image);
}

Status RigImpl::accept_image(const cv::Mat& image) {
  cv::Mat grey;
  if (image.channels() == 3) {
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  } else {
    grey = image;
  }
  auto light = std::make_shared<cv::Mat>(grey.size(), CV_32F);
  for (int y = 0; y < grey.rows; ++y) {
    const uint8_t* in = grey.ptr<uint8_t>(y);
    float* out = light->ptr<float>(y);
    for (int x = 0; x < grey.cols; ++x) out[x] = gamma_lut_[in[x]];
  }
  if (pattern_blur_px_ > 0) cv::GaussianBlur(*light, *light, cv::Size(0, 0), pattern_blur_px_);
  const Nanoseconds latency = sim_.projector.latency_frames * projector_period();
  const Nanoseconds now = clock_.now();
  std::lock_guard lock(mutex_);
  displayed_.push_back({now + latency, std::move(light)});
  // Keep a second of history for cameras that render slightly behind the clock.
  while (displayed_.size() > 2 && displayed_[1].from < now - kNanosecondsPerSecond) displayed_.pop_front();
  return {};
}

std::optional<RayHit> RigImpl::surface_along(const Eigen::Vector3d& origin,
                                             const Eigen::Vector3d& dir) const {
  const RayHit hit = caster_->cast(Ray{origin.cast<float>(), dir.normalized().cast<float>()});
  if (!hit.hit) return std::nullopt;
  return hit;
}

Result<Eigen::Vector3d> RigImpl::place(const Target& target, const std::string& where) const {
  if (const auto* spot = std::get_if<SpotTarget>(&target)) {
    for (const auto& s : named_spots(sim_.shell.kind)) {
      if (s.name != spot->name) continue;
      const Eigen::Vector3d origin(s.xy_mm.x(), s.xy_mm.y(), wall_z_ + 100);
      if (auto hit = surface_along(origin, -Eigen::Vector3d::UnitZ())) {
        return Eigen::Vector3d(origin - hit->distance * Eigen::Vector3d::UnitZ());
      }
      return make_error(fmt::format("{}: spot \"{}\" is not on this shell", where, spot->name));
    }
    std::string names;
    for (const auto& s : named_spots(sim_.shell.kind)) names += (names.empty() ? "" : ", ") + s.name;
    return make_error(fmt::format("{}: unknown spot \"{}\" for a {} shell (known: {})", where,
                                  spot->name, to_string(sim_.shell.kind), names));
  }
  Eigen::Vector3d dir;
  if (const auto* pro2 = std::get_if<Pro2Target>(&target)) {
    auto ray = projector_truth_.model.unproject(pro2->uv);
    if (!ray) return make_error(fmt::format("{}: projector pixel outside the lens's field", where));
    dir = projector_truth_.projector_from_rig.rotation.conjugate() * *ray;
  } else {
    dir = std::get<RigTarget>(target).point_mm - projector_center_rig_;
  }
  if (auto hit = surface_along(projector_center_rig_, dir)) {
    return Eigen::Vector3d(projector_center_rig_ + hit->distance * dir.normalized());
  }
  return make_error(fmt::format("{}: the projector's ray there misses the shell", where));
}

Status RigImpl::set_scenario(const Scenario& scenario, Nanoseconds start) {
  std::vector<PlacedActor> placed;
  for (size_t i = 0; i < scenario.actors.size(); ++i) {
    const Actor& actor = scenario.actors[i];
    PlacedActor p{actor, {}};
    Eigen::Vector3d point = Eigen::Vector3d::Zero();
    double height = 0;
    for (size_t k = 0; k < actor.keys.size(); ++k) {
      const Key& key = actor.keys[k];
      if (key.at) {
        auto at = place(*key.at, fmt::format("actors[{}].keys[{}].at", i, k));
        if (!at) return at.error();
        point = *at;
      }
      if (key.height_mm) height = *key.height_mm;
      p.keys.push_back({start + static_cast<Nanoseconds>(key.t_s * 1e9), point, height});
    }
    placed.push_back(std::move(p));
  }
  std::lock_guard lock(mutex_);
  actors_ = std::move(placed);
  return {};
}

Status RigImpl::show_jig(std::optional<int> view) {
  if (view && (*view < 0 || *view >= static_cast<int>(jig_.rig_from_board.size()))) {
    return make_error(fmt::format("jig: view {} does not exist (0 to {})", *view,
                                  jig_.rig_from_board.size() - 1));
  }
  std::lock_guard lock(mutex_);
  jig_view_ = view;
  jig_script_start_.reset();
  return {};
}

Status RigImpl::move_jig_by_hand() {
  const Nanoseconds now = clock_.now();
  std::lock_guard lock(mutex_);
  jig_view_.reset();
  jig_script_start_ = now;
  return {};
}

std::optional<JigScriptState> RigImpl::jig_script_at(Nanoseconds t) const {
  std::optional<Nanoseconds> start;
  {
    std::lock_guard lock(mutex_);
    start = jig_script_start_;
  }
  if (!start) return std::nullopt;
  return jig_script_->at(t - *start);
}

std::optional<RigImpl::ActorState> RigImpl::state_of(const PlacedActor& a, Nanoseconds t) const {
  if (a.keys.empty() || t < a.keys.front().t || t > a.keys.back().t) return std::nullopt;
  size_t k = 0;
  while (k + 1 < a.keys.size() && a.keys[k + 1].t < t) ++k;
  const PlacedKey& k0 = a.keys[k];
  const PlacedKey& k1 = a.keys[std::min(k + 1, a.keys.size() - 1)];
  const double span = static_cast<double>(k1.t - k0.t);
  const double s = span > 0 ? std::clamp(static_cast<double>(t - k0.t) / span, 0.0, 1.0) : 0.0;
  const Eigen::Vector3d between = (1 - s) * k0.point_rig + s * k1.point_rig;
  // Straight lines between keys cut under a curved shell: follow the surface by casting from
  // the projector through the interpolated point.
  const Eigen::Vector3d dir = (between - projector_center_rig_).normalized();
  ActorState state{a.actor.kind, a.actor.glove, between, Eigen::Vector3d::UnitZ(),
                   (1 - s) * k0.height_mm + s * k1.height_mm};
  if (auto hit = surface_along(projector_center_rig_, dir)) {
    state.contact = projector_center_rig_ + hit->distance * dir;
    state.normal = hit->normal.cast<double>();
  }
  return state;
}

std::vector<ActorTruth> RigImpl::actors_at(Nanoseconds t) const {
  std::lock_guard lock(mutex_);
  std::vector<ActorTruth> out;
  for (const auto& a : actors_) {
    auto state = state_of(a, t);
    if (!state) continue;
    ActorTruth truth{a.actor.name, a.actor.kind, a.actor.glove, state->contact,
                     gfx3_from_rig() * state->contact, state->normal, state->height, std::nullopt};
    // The pixel that lights the point, if the projector reaches it unoccluded.
    const Eigen::Vector3d v = state->contact - projector_center_rig_;
    if (auto hit = surface_along(projector_center_rig_, v); hit && hit->distance > v.norm() - 0.5) {
      auto uv = projector_truth_.model.project(projector_truth_.projector_from_rig * state->contact);
      if (uv && projector_truth_.model.contains(*uv)) truth.pro2 = *uv;
    }
    out.push_back(std::move(truth));
  }
  return out;
}

// Light i is on while the line ir_illuminator_i is active; a light without a line stays off
// (the board check rejects lines without a light).
std::vector<bool> RigImpl::lights_on() const {
  std::vector<bool> on(illuminator_lines_.size(), false);
  for (size_t i = 0; i < on.size(); ++i) on[i] = illuminator_lines_[i] && illuminator_lines_[i]->is_active().value();
  return on;
}

bool RigImpl::filter_in(size_t camera) const {
  return filter_lines_[camera] && filter_lines_[camera]->is_active().value();
}

void RigImpl::build_camera_view(CameraView& view) const {
  const ImageSize size = view.truth.model.size();
  const int w = size.width, h = size.height;
  const Rigid3d rig_from_camera = view.truth.camera_from_rig.inverse();
  const Eigen::Vector3d center = rig_from_camera.translation;
  view.map_u = cv::Mat(h, w, CV_32F, cv::Scalar(kNoPixel));
  view.map_v = cv::Mat(h, w, CV_32F, cv::Scalar(kNoPixel));
  view.visible_gain = cv::Mat(h, w, CV_32F, cv::Scalar(0));
  view.points = cv::Mat(h, w, CV_32FC3, cv::Scalar::all(std::numeric_limits<float>::quiet_NaN()));
  view.vignetting = cv::Mat(h, w, CV_32F);
  for (size_t l = 0; l < illuminators_.size(); ++l) view.ir_background.emplace_back(h, w, CV_32F, cv::Scalar(0));

  // Pixel corners, for the jig's supersampling; pixel centres for the rays.
  view.corner_normalized = cv::Mat(h + 1, w + 1, CV_32FC2);
  for (int y = 0; y <= h; ++y) {
    for (int x = 0; x <= w; ++x) {
      auto n = view.truth.model.normalized_from_pixel({x - 0.5, y - 0.5});
      view.corner_normalized.at<cv::Vec2f>(y, x) =
          n ? cv::Vec2f(static_cast<float>(n->x()), static_cast<float>(n->y())) : cv::Vec2f(0, 0);
    }
  }
  const auto& k = view.truth.model.intrinsics();
  const double corner_r2 = std::pow(std::max(k.cx, w - 1 - k.cx), 2) + std::pow(std::max(k.cy, h - 1 - k.cy), 2);
  std::vector<Ray> rays(static_cast<size_t>(w) * h);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const double r2 = (std::pow(x - k.cx, 2) + std::pow(y - k.cy, 2)) / corner_r2;
      view.vignetting.at<float>(y, x) = static_cast<float>(1.0 - view.config.vignetting * r2);
      auto ray = view.truth.model.unproject({x, y});
      Ray& r = rays[static_cast<size_t>(y) * w + x];
      r.origin = center.cast<float>();
      r.direction = ray ? Eigen::Vector3f((rig_from_camera.rotation * *ray).cast<float>()) : Eigen::Vector3f::UnitZ();
      if (!ray) r.t_max = 0;
    }
  }
  std::vector<RayHit> hits(rays.size());
  caster_->cast(rays, hits, {.threads = 0, .coherent = true});

  // Where the projector's light lands for each pixel, and whether the shell shadows it.
  std::vector<Ray> to_projector(rays.size());
  std::vector<Eigen::Vector3d> lit(rays.size(), Eigen::Vector3d::Constant(std::nan("")));
  std::vector<Eigen::Vector3d> lit_normal(rays.size(), Eigen::Vector3d::Zero());
  for (size_t i = 0; i < rays.size(); ++i) {
    const Eigen::Vector3d dir = rays[i].direction.cast<double>();
    if (hits[i].hit) {
      lit[i] = center + hits[i].distance * dir;
      lit_normal[i] = hits[i].normal.cast<double>();
      view.points.at<cv::Vec3f>(static_cast<int>(i) / w, static_cast<int>(i) % w) =
          cv::Vec3f(static_cast<float>(lit[i].x()), static_cast<float>(lit[i].y()), static_cast<float>(lit[i].z()));
    } else if (rays[i].t_max > 0 && dir.z() > 1e-6) {
      lit[i] = center + (wall_z_ - center.z()) / dir.z() * dir;  // the background wall
      lit_normal[i] = -Eigen::Vector3d::UnitZ();
    }
    const Eigen::Vector3d v = lit[i] - projector_center_rig_;
    to_projector[i] = Ray{projector_center_rig_.cast<float>(), v.normalized().cast<float>()};
    // Slightly short of the point, so that the point's own triangle does not shadow it.
    to_projector[i].t_max = std::isfinite(v.norm()) ? static_cast<float>(v.norm() - 0.5) : 0.0f;
  }
  std::vector<RayHit> blocked(rays.size());
  caster_->cast(to_projector, blocked, {.threads = 0, .coherent = false});

  for (size_t i = 0; i < rays.size(); ++i) {
    const int y = static_cast<int>(i) / w, x = static_cast<int>(i) % w;
    if (!lit[i].allFinite()) continue;
    const float vignetting = view.vignetting.at<float>(y, x);
    if (hits[i].hit) {
      for (size_t l = 0; l < illuminators_.size(); ++l) {
        view.ir_background[l].at<float>(y, x) =
            static_cast<float>(kIrBackgroundDn * ir_irradiance(illuminators_[l], lit[i], lit_normal[i])) * vignetting;
      }
    }
    if (blocked[i].hit) continue;  // shadowed from the projector
    auto uv = projector_truth_.model.project(projector_truth_.projector_from_rig * lit[i]);
    if (!uv) continue;
    const Eigen::Vector3d v = lit[i] - projector_center_rig_;
    const double d = v.norm();
    const double cosine = std::abs(lit_normal[i].dot(v / d));
    const double albedo = hits[i].hit ? 1.0 : sim_.material.background_albedo;
    view.map_u.at<float>(y, x) = static_cast<float>(uv->x());
    view.map_v.at<float>(y, x) = static_cast<float>(uv->y());
    view.visible_gain.at<float>(y, x) = static_cast<float>(
        kVisibleWhiteDn * albedo * cosine * std::pow(kProjectorReferenceMm / d, 2)) * vignetting;
  }
  // Stored through the camera's lens blur (see render()).
  for (auto& background : view.ir_background) cv::GaussianBlur(background, background, cv::Size(0, 0), kCameraBlurPx);
}

Status RigImpl::build() {
  auto shell = make_shell(sim_.shell);
  if (!shell) return make_error(fmt::format("{}: sim.shell: {}", board_.source_file.string(), shell.error().message));
  shell_ = std::move(*shell);
  auto caster = RayCaster::create(shell_);
  if (!caster) return caster.error();
  caster_ = std::make_unique<RayCaster>(std::move(*caster));
  wall_z_ = bounding_box(shell_).max().z() + sim_.material.background_distance_mm;

  for (const auto& l : sim_.ir_illuminators) {
    const double sigma = l.beam_deg * std::numbers::pi / 180.0 / 2.3548;  // FWHM -> sigma
    illuminators_.push_back({l.pose.position_mm, (l.pose.look_at_mm - l.pose.position_mm).normalized(),
                             sigma, sigma / 4, l.power, l.hot_spot});
  }
  for (size_t i = 0; i < board_.cameras.size(); ++i) {
    const auto& c = board_.cameras[i];
    const auto& s = sim_.cameras[i];
    auto model = CameraModel::create(c.resolution,
                                     {s.lens.focal_px.x(), s.lens.focal_px.y(), s.lens.principal_point_px.x(),
                                      s.lens.principal_point_px.y()},
                                     s.lens.distortion);
    if (!model) return make_error(fmt::format("sim.cameras[{}]: {}", i, model.error().message));
    camera_truths_.push_back({c.name, *model, camera_from_world_look_at(s.pose.position_mm, s.pose.look_at_mm, s.pose.up)});
  }
  const auto& p = sim_.projector;
  auto projector_model = CameraModel::create(
      board_.projectors[0].resolution,
      {p.lens.focal_px.x(), p.lens.focal_px.y(), p.lens.principal_point_px.x(), p.lens.principal_point_px.y()},
      p.lens.distortion);
  if (!projector_model) return make_error("sim.projector: " + projector_model.error().message);
  projector_truth_ = {*projector_model, camera_from_world_look_at(p.pose.position_mm, p.pose.look_at_mm, p.pose.up)};
  projector_center_rig_ = p.pose.position_mm;
  const double mean_depth = (bounding_box(shell_).center().cast<double>() - projector_center_rig_).norm();
  const double scatter_px = sim_.material.scatter_mm * p.lens.focal_px.x() / mean_depth;
  pattern_blur_px_ = std::sqrt(p.blur_px * p.blur_px + scatter_px * scatter_px);

  gamma_lut_.resize(256);
  for (int v = 0; v < 256; ++v) {
    gamma_lut_[v] = static_cast<float>(p.black_level + (1 - p.black_level) * std::pow(v / 255.0, p.gamma));
  }
  // A uniform 16-bit index into the normal's quantiles is a normal sample (to 1/65,536 in
  // probability, tails to 4.3 sigma); the table fits in cache, so noise costs a random number
  // and a lookup per pixel.
  normal_quantiles_.resize(1 << 16);
  for (size_t i = 0; i < normal_quantiles_.size(); ++i) {
    const double probability = (static_cast<double>(i) + 0.5) / static_cast<double>(normal_quantiles_.size());
    normal_quantiles_[i] = static_cast<float>(std::sqrt(2.0) * inverse_erf(2 * probability - 1));
  }
  sigma_lut_.resize(4 * 400);
  for (size_t i = 0; i < sigma_lut_.size(); ++i) {
    const double signal = i / 4.0;
    sigma_lut_[i] = static_cast<float>(std::sqrt(std::pow(sim_.noise.read_noise_dn, 2) +
                                                 std::pow(sim_.noise.shot_noise, 2) * 255.0 * signal));
  }

  views_.resize(board_.cameras.size());
  for (size_t i = 0; i < views_.size(); ++i) {
    views_[i].truth = camera_truths_[i];
    views_[i].fps = board_.cameras[i].fps;
    views_[i].config = sim_.cameras[i];
    controls_.emplace_back();
    controls_.back().exposure_ms = sim_.cameras[i].exposure_ms;
    controls_.back().gain = sim_.cameras[i].gain;
    build_camera_view(views_[i]);
    cameras_.push_back(std::make_unique<SimCamera>(
        *this, i, board_.cameras[i].name, board_.cameras[i].resolution, board_.cameras[i].fps,
        SimCameraClock(sim_.camera_timing, i, board_.cameras.size(), board_.cameras[i].fps, sim_.seed)));
  }
  projector_ = std::make_unique<SimProjector>(*this, board_.projectors[0].name,
                                              board_.projectors[0].resolution, board_.projectors[0].refresh_hz);
  for (const auto& g : board_.gpio) gpio_.emplace(g.role, std::make_unique<SimGpio>(g.role));
  // Looked up once: every frame reads them.
  auto line = [&](const std::string& role) -> const SimGpio* {
    auto it = gpio_.find(role);
    return it == gpio_.end() ? nullptr : it->second.get();
  };
  for (size_t i = 0; i < illuminators_.size(); ++i) illuminator_lines_.push_back(line(fmt::format("ir_illuminator_{}", i)));
  for (size_t i = 0; i < views_.size(); ++i) filter_lines_.push_back(line(fmt::format("ir_filter_{}", i)));

  // The jig's poses: in front of the cameras where the shell would be, tilted at random.
  jig_ = {sim_.jig.board.squares_x, sim_.jig.board.squares_y, sim_.jig.board.square_mm, {}};
  std::mt19937_64 jig_rng(splitmix64(sim_.seed ^ 0x4A16));
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const Eigen::Vector3d pattern_centre((jig_.squares_x - 2) * jig_.square_mm / 2,
                                       (jig_.squares_y - 2) * jig_.square_mm / 2, 0);
  for (int v = 0; v < sim_.jig.views; ++v) {
    const double deg = std::numbers::pi / 180;
    const Eigen::Matrix3d tilt = (Eigen::AngleAxisd(unit(jig_rng) * 20 * deg, Eigen::Vector3d::UnitZ()) *
                                  Eigen::AngleAxisd(unit(jig_rng) * 30 * deg, Eigen::Vector3d::UnitY()) *
                                  Eigen::AngleAxisd(unit(jig_rng) * 30 * deg, Eigen::Vector3d::UnitX()))
                                     .toRotationMatrix();
    const Eigen::Vector3d centre(unit(jig_rng) * 30, unit(jig_rng) * 25, 45 + unit(jig_rng) * 30);
    jig_.rig_from_board.emplace_back(tilt, centre - tilt * pattern_centre);
  }
  printed_board_ = std::make_unique<PrintedBoard>(sim_.jig.board);
  sim_jig_ = std::make_unique<SimJig>(*this, sim_.jig.board,
                                      sim_.jig.views);
  jig_script_ = std::make_unique<JigScript>(jig_.rig_from_board);

  // Nothing shown yet: the projector shows black.
  displayed_.push_back({std::numeric_limits<Nanoseconds>::min(),
                        std::make_shared<cv::Mat>(board_.projectors[0].resolution.height,
                                                  board_.projectors[0].resolution.width, CV_32F,
                                                  cv::Scalar(gamma_lut_[0]))});
  logger().info("simulated rig: {} shell, {} triangles, {} cameras, wall at z = {:.0f} mm",
                to_string(sim_.shell.kind), shell_.triangles.size(), views_.size(), wall_z_);
  return {};
}

void RigImpl::add_actor(const CameraView& view, const ActorState& state, const std::vector<bool>& on,
                        cv::Mat& signal) const {
  double irradiance = 0;
  for (size_t l = 0; l < illuminators_.size(); ++l) {
    if (on[l]) irradiance += ir_irradiance(illuminators_[l], state.contact, state.normal);
  }
  if (irradiance <= 0) return;
  const ActorOptics optics = optics_of(state.kind, state.glove);
  const Eigen::Vector3d in_camera = view.truth.camera_from_rig * state.contact;
  const double scatter2 = std::pow(sim_.material.scatter_mm, 2);
  const double spread2 = std::pow(optics.sigma0_mm, 2) + std::pow(kSpreadPerMm * state.height, 2);
  // The camera's lens blur, as millimetres on the shell at this distance: the spot is added
  // already blurred, so that IR frames need no per-frame blur (render()).
  const double lens2 = std::pow(kCameraBlurPx * in_camera.z() / view.truth.model.intrinsics().fx, 2);
  const double sigma2 = spread2 + scatter2 + lens2;
  const double flux_ratio = (std::pow(optics.sigma0_mm, 2) + scatter2 + lens2) / sigma2;
  const double coupling = 1 + kCouplingGain * std::exp(-state.height / kCouplingMm);
  const double transmit2 = std::pow(sim_.material.transmittance, 2) / std::pow(0.6, 2);
  // A contact spot's peak, before the lens blur, is kContactDn (times lighting and albedo).
  const double lens_peak = (std::pow(optics.sigma0_mm, 2) + scatter2) / (std::pow(optics.sigma0_mm, 2) + scatter2 + lens2);
  const double amplitude = kContactDn / (1 + kCouplingGain) * irradiance * optics.albedo *
                           coupling * flux_ratio * lens_peak * transmit2;

  auto centre = view.truth.model.project(in_camera);
  if (!centre) return;
  const double radius_px = 3.5 * std::sqrt(sigma2) * view.truth.model.intrinsics().fx / in_camera.z() + 3;
  const int x0 = std::max(0, static_cast<int>(centre->x() - radius_px));
  const int x1 = std::min(signal.cols - 1, static_cast<int>(centre->x() + radius_px));
  const int y0 = std::max(0, static_cast<int>(centre->y() - radius_px));
  const int y1 = std::min(signal.rows - 1, static_cast<int>(centre->y() + radius_px));
  const float inv_two_sigma2 = static_cast<float>(0.5 / sigma2);
  const cv::Vec3f c(static_cast<float>(state.contact.x()), static_cast<float>(state.contact.y()),
                    static_cast<float>(state.contact.z()));
  for (int y = y0; y <= y1; ++y) {
    const cv::Vec3f* points = view.points.ptr<cv::Vec3f>(y);
    const float* vignetting = view.vignetting.ptr<float>(y);
    float* out = signal.ptr<float>(y);
    for (int x = x0; x <= x1; ++x) {
      const cv::Vec3f d = points[x] - c;
      const float d2 = d.dot(d);
      if (!(d2 < 30 * sigma2)) continue;  // also skips NaN: no shell there
      out[x] += static_cast<float>(amplitude) * std::exp(-d2 * inv_two_sigma2) * vignetting[x];
    }
  }
}

void RigImpl::render_jig(const CameraView& view, const Rigid3d& rig_from_board, cv::Mat& signal) const {
  const Rigid3d board_from_rig = rig_from_board.inverse();
  const Rigid3d board_from_camera = board_from_rig * view.truth.camera_from_rig.inverse();
  const Eigen::Matrix3f r = board_from_camera.rotation_matrix().cast<float>();
  const Eigen::Vector3f o = board_from_camera.translation.cast<float>();
  constexpr int kSub = 4;  // 4 x 4 samples per pixel: anti-aliased edges for sub-pixel corners
  for (int y = 0; y < signal.rows; ++y) {
    float* out = signal.ptr<float>(y);
    const float* vignetting = view.vignetting.ptr<float>(y);
    for (int x = 0; x < signal.cols; ++x) {
      const cv::Vec2f c00 = view.corner_normalized.at<cv::Vec2f>(y, x);
      const cv::Vec2f c10 = view.corner_normalized.at<cv::Vec2f>(y, x + 1);
      const cv::Vec2f c01 = view.corner_normalized.at<cv::Vec2f>(y + 1, x);
      const cv::Vec2f c11 = view.corner_normalized.at<cv::Vec2f>(y + 1, x + 1);
      float sum = 0;
      for (int sy = 0; sy < kSub; ++sy) {
        const float fy = (static_cast<float>(sy) + 0.5f) / kSub;
        for (int sx = 0; sx < kSub; ++sx) {
          const float fx = (static_cast<float>(sx) + 0.5f) / kSub;
          const cv::Vec2f n = (1 - fy) * ((1 - fx) * c00 + fx * c10) + fy * ((1 - fx) * c01 + fx * c11);
          const Eigen::Vector3f d = r * Eigen::Vector3f(n[0], n[1], 1.0f);
          float value = 0.08f;  // the dark bench behind the board
          if (d.z() * o.z() < 0) {
            const float t = -o.z() / d.z();
            const float print = printed_board_->reflectance(o.x() + t * d.x(), o.y() + t * d.y());
            if (print >= 0) value = print;
          }
          sum += value;
        }
      }
      out[x] = kJigWhiteDn * sum / (kSub * kSub) * vignetting[x];
    }
  }
}

cv::Mat RigImpl::render(size_t index, Nanoseconds t, uint64_t sequence) const {
  const CameraView& view = views_.at(index);
  cv::Mat signal(view.map_u.size(), CV_32F, cv::Scalar(0));
  std::shared_ptr<const cv::Mat> light;
  std::vector<ActorState> actors;
  std::optional<Rigid3d> rig_from_board;
  {
    std::lock_guard lock(mutex_);
    if (jig_view_) rig_from_board = jig_.rig_from_board[static_cast<size_t>(*jig_view_)];
    if (jig_script_start_) rig_from_board = jig_script_->at(t - *jig_script_start_).rig_from_board;
    for (const auto& d : displayed_) {
      if (d.from <= t) light = d.light;
    }
    for (const auto& a : actors_) {
      if (auto state = state_of(a, t)) actors.push_back(*state);
    }
  }
  // The camera's lens blur: applied here to the checkerboard and the projected light; the IR
  // background maps are stored blurred and the IR spots are added blurred, so that IR frames
  // (training, real time) skip this pass. Light leaking through the IR-pass filter (2 %) is
  // left unblurred for the same reason.
  if (rig_from_board) {
    render_jig(view, *rig_from_board, signal);
    cv::GaussianBlur(signal, signal, cv::Size(0, 0), kCameraBlurPx);
  } else {
    if (light) {
      cv::remap(*light, signal, view.map_u, view.map_v, cv::INTER_LINEAR, cv::BORDER_CONSTANT, 0);
      const bool filtered = filter_in(index);
      signal = signal.mul(view.visible_gain, filtered ? kVisibleLeak : 1.0);
      if (!filtered) cv::GaussianBlur(signal, signal, cv::Size(0, 0), kCameraBlurPx);
    }
    const std::vector<bool> on = lights_on();
    for (size_t l = 0; l < on.size(); ++l) {
      if (on[l]) signal += view.ir_background[l];
    }
    for (const auto& a : actors) add_actor(view, a, on, signal);
  }
  const double exposure = controls_[index].exposure_ms.load() / kReferenceExposureMs * controls_[index].gain.load();
  if (exposure != 1.0) signal *= exposure;

  // Read and shot noise from a generator seeded by (seed, camera, sequence): frames differ
  // from each other and repeat exactly for the same seed. xorshift64* gives four 16-bit
  // quantile indices per step.
  uint64_t state = splitmix64(sim_.seed ^ splitmix64(index * 0x1000193ull + sequence)) | 1;
  uint64_t bits = 0;
  int left = 0;
  cv::Mat image(signal.size(), CV_8UC1);
  const float max_index = static_cast<float>(sigma_lut_.size() - 1);
  for (int y = 0; y < signal.rows; ++y) {
    const float* in = signal.ptr<float>(y);
    uint8_t* out = image.ptr<uint8_t>(y);
    for (int x = 0; x < signal.cols; ++x) {
      if (left == 0) {
        state ^= state >> 12;
        state ^= state << 25;
        state ^= state >> 27;
        bits = state * 0x2545F4914F6CDD1Dull;
        left = 4;
      }
      const float z = normal_quantiles_[bits & 0xFFFF];
      bits >>= 16;
      --left;
      const float s = std::max(in[x], 0.0f);
      const float sigma = sigma_lut_[static_cast<size_t>(std::min(s * 4.0f, max_index))];
      out[x] = static_cast<uint8_t>(std::clamp(std::lrint(s + sigma * z), 0l, 255l));
    }
  }
  return image;
}

}  // namespace

std::vector<Eigen::Vector3d> JigTruth::corners_board() const {
  std::vector<Eigen::Vector3d> corners;
  for (int j = 0; j < squares_y - 1; ++j) {
    for (int i = 0; i < squares_x - 1; ++i) corners.emplace_back(i * square_mm, j * square_mm, 0);
  }
  return corners;
}

Result<std::unique_ptr<Rig>> Rig::create(const Board& board, Clock& clock) {
  if (!board.sim) {
    return make_error(fmt::format("{}: not a simulated board (no sim section)", board.source_file.string()));
  }
  auto rig = std::make_unique<RigImpl>(board, clock);
  if (auto status = rig->build(); !status) return status.error();
  return std::unique_ptr<Rig>(std::move(rig));
}

std::vector<cv::Mat> render_frame_set(const Rig& rig, Nanoseconds t, uint64_t sequence) {
  std::vector<cv::Mat> frames(rig.camera_count());
  std::vector<std::thread> threads;
  for (size_t c = 0; c < frames.size(); ++c) threads.emplace_back([&, c] { frames[c] = rig.render(c, t, sequence); });
  for (auto& th : threads) th.join();
  return frames;
}

}  // namespace touchshell::sim
