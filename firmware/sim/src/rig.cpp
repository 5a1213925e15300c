// The simulated rig: its devices (cameras, projector, GPIO, jig), the scene (the shell, the
// lights, the actors of a scenario) and building it from the board. Forming the images is in
// rig_render.cpp.
#include "rig_impl.h"

namespace touchshell::sim {
namespace detail {

Status SimTrigger::start(double hz, Nanoseconds pulse) {
  auto checked = trigger_period(hz, pulse);
  if (!checked) return make_error(fmt::format("camera trigger {}: {}", name_, checked.error().message));
  const Nanoseconds period = *checked;
  const Nanoseconds now = clock_.now();
  std::lock_guard lock(mutex_);
  train_ = Train{(now / period + 1) * period, period};  // from the next frame boundary
  return {};
}

void SimTrigger::stop() {
  std::lock_guard lock(mutex_);
  train_.reset();
}

std::optional<SimTrigger::Train> SimTrigger::train() const {
  std::lock_guard lock(mutex_);
  return train_;
}

Status SimCamera::start() {
  const Nanoseconds period = period_of(fps_);
  const Nanoseconds now = rig_.clock().now();
  t0_ = triggered_ ? std::numeric_limits<Nanoseconds>::min() : (now / period + 1) * period;  // the next frame boundary
  started_at_ = now;
  // A triggered camera's sequences go on across starts, as the train's pulses do; a free
  // one starts again at 0.
  sequence_base_ = triggered_ ? sequence_base_ + sequence_ : 0;
  sequence_ = 0;
  started_ = true;
  return {};
}

Status SimCamera::follow_trigger() {
  // As long as sensing waits for a silent camera before it leaves the camera out.
  constexpr Nanoseconds kWait = 250'000'000, kPoll = 1'000'000;
  Clock& clock = rig_.clock();
  const SimTrigger* trigger = rig_.sim_trigger();
  const Nanoseconds give_up = clock.now() + kWait;
  std::optional<SimTrigger::Train> train;
  while (!(train = trigger ? trigger->train() : std::nullopt)) {
    if (clock.now() >= give_up) return make_error(fmt::format("camera {}: triggered externally, and camera_trigger is not pulsing", name_));
    clock.sleep_until(clock.now() + kPoll);
  }
  if (train->first != t0_) {
    // A new train (or a new start): the frames of its pulses from the camera's start on; a
    // reader too slow for them loses them as for a free camera.
    sequence_base_ += sequence_;
    t0_ = train->first;
    sequence_ = started_at_ <= t0_ ? 0 : static_cast<uint64_t>((started_at_ - t0_ + train->period - 1) / train->period);
  }
  return {};
}

Result<Frame> SimCamera::next_frame() {
  if (!started_) return make_error(fmt::format("camera {}: next_frame() before start()", name_));
  if (triggered_) {
    if (auto s = follow_trigger(); !s) return s.error();
  }
  rig_.clock().sleep_until(timing_.arrival(sequence_, t0_));
  // A real camera keeps its own pace: frames the reader was too slow for are lost (a frame
  // whose successor has arrived too is gone from a driver's queue).
  const Nanoseconds now = rig_.clock().now();
  while (timing_.arrival(sequence_ + 1, t0_) <= now) ++sequence_;
  const Nanoseconds t = timing_.capture(sequence_, t0_);
  Frame frame;
  frame.sequence = sequence_base_ + sequence_++;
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

std::shared_ptr<const cv::Mat> Displayed::light(const std::vector<float>& gamma_lut, double blur_px) {
  std::lock_guard lock(mutex_);
  if (light_) return light_;
  auto light = std::make_shared<cv::Mat>(grey_.size(), CV_32F);
  for (int y = 0; y < grey_.rows; ++y) {
    const uint8_t* in = grey_.ptr<uint8_t>(y);
    float* out = light->ptr<float>(y);
    for (int x = 0; x < grey_.cols; ++x) out[x] = gamma_lut[in[x]];
  }
  if (blur_px > 0) cv::GaussianBlur(*light, *light, cv::Size(0, 0), blur_px);
  light_ = std::move(light);
  lit_ = true;
  return light_;
}

void Displayed::let_light_go() {
  std::lock_guard lock(mutex_);
  lit_ = false;
  light_.reset();  // a camera rendering from it holds its own reference
}

Status RigImpl::accept_image(const cv::Mat& image) {
  cv::Mat grey;
  if (image.channels() == 3) {
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  } else {
    grey = image.clone();  // the caller may draw its next picture into the same image
  }
  const Nanoseconds latency = sim_.projector.latency_frames * projector_period();
  const Nanoseconds now = clock_.now();
  auto shown = std::make_shared<Displayed>(now + latency, std::move(grey));
  std::lock_guard lock(mutex_);
  displayed_.push_back(shown);
  // Keep what cameras rendering behind the clock may still ask for: every picture shown
  // since the history's start, and the one showing at its start.
  while (displayed_.size() > 2 && displayed_[1]->from() < now - projector_history_) displayed_.pop_front();
  to_light_ = std::move(shown);  // one the lighter has not reached yet is left to the cameras
  if (!lighter_.joinable()) lighter_ = std::thread([this] { light_pictures(); });
  picture_shown_.notify_one();
  return {};
}

RigImpl::~RigImpl() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  picture_shown_.notify_one();
  if (lighter_.joinable()) lighter_.join();
}

void RigImpl::light_pictures() {
  std::unique_lock lock(mutex_);
  while (true) {
    picture_shown_.wait(lock, [this] { return stopping_ || to_light_; });
    if (stopping_) return;
    const std::shared_ptr<Displayed> picture = std::move(to_light_);
    to_light_.reset();
    lock.unlock();
    picture->light(gamma_lut_, pattern_blur_px_);
    lock.lock();
    let_older_light_go();
  }
}

void RigImpl::let_older_light_go() const {
  size_t lit = 0;
  for (auto it = displayed_.rbegin(); it != displayed_.rend(); ++it) {
    if ((*it)->lit() && ++lit > kLitPictures) (*it)->let_light_go();
  }
}

std::shared_ptr<const cv::Mat> RigImpl::projected_light(Nanoseconds t) const {
  std::shared_ptr<Displayed> shown;
  {
    std::lock_guard lock(mutex_);
    for (const auto& d : displayed_) {
      if (d->from() <= t) shown = d;
    }
  }
  if (!shown) return nullptr;
  const bool was_lit = shown->lit();
  auto light = shown->light(gamma_lut_, pattern_blur_px_);
  if (!was_lit) {
    std::lock_guard lock(mutex_);
    let_older_light_go();
  }
  return light;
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

  double camera_lag_s = 0;
  for (const auto& c : board_.cameras) camera_lag_s = std::max(camera_lag_s, 1.0 / c.fps);
  const auto& timing = sim_.camera_timing;
  camera_lag_s += (timing.delivery_skew_ms + timing.delivery_jitter_ms + 2e-3 * timing.trigger_jitter_us) / 1e3;
  projector_history_ = static_cast<Nanoseconds>(std::llround((2 * camera_lag_s + 0.2) * 1e9));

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
        SimCameraClock(sim_.camera_timing, i, board_.cameras.size(), board_.cameras[i].fps, sim_.seed, board_.cameras[i].external_trigger),
        board_.cameras[i].external_trigger));
  }
  if (board_.camera_trigger) trigger_ = std::make_unique<SimTrigger>(clock_);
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
  displayed_.push_back(std::make_shared<Displayed>(
      std::numeric_limits<Nanoseconds>::min(),
      cv::Mat(board_.projectors[0].resolution.height, board_.projectors[0].resolution.width, CV_8UC1, cv::Scalar(0))));
  logger().info("simulated rig: {} shell, {} triangles, {} cameras, wall at z = {:.0f} mm",
                to_string(sim_.shell.kind), shell_.triangles.size(), views_.size(), wall_z_);
  return {};
}

}  // namespace detail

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
  auto rig = std::make_unique<detail::RigImpl>(board, clock);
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