#include "touchshell/app/training.h"

#include <fmt/format.h>

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <map>
#include <fstream>
#include <mutex>
#include <regex>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "touchshell/app/test_hooks.h"
#include "touchshell/core/latest.h"
#include "touchshell/core/log.h"
#include "touchshell/core/mesh_io.h"
#include "touchshell/devices/clock.h"
#include "touchshell/devices/ir_mode.h"
#include "touchshell/patient/patient.h"
#include "touchshell/render/content_fit.h"
#include "touchshell/render/head_generator.h"
#include "touchshell/render/render_loop.h"
#include "touchshell/render/scene.h"
#include "touchshell/sense/engine.h"
#include "touchshell/sense/pipeline.h"

namespace touchshell::app {
namespace {

spdlog::logger& logger() {
  static spdlog::logger& l = log::category("daemon");
  return l;
}

}  // namespace

const char* to_string(BootState s) {
  switch (s) {
    case BootState::training: return "training";
    case BootState::calibration_needed: return "calibration_needed";
    case BootState::calibrating: return "calibrating";
  }
  return "?";
}

BootDecision decide_boot(bool has_active, const Status& loaded, bool may_calibrate, const std::string& cameras_missing) {
  if (has_active && loaded) return {BootState::training, "the active calibration is loaded"};
  // Never run on a broken calibration, and never replace one without being asked.
  if (has_active) return {BootState::calibration_needed, "the active calibration cannot be used: " + loaded.error().message};
  if (may_calibrate && !cameras_missing.empty()) {
    return {BootState::calibration_needed, "this shell has no calibration yet, and it cannot make one: " + cameras_missing};
  }
  if (may_calibrate) return {BootState::calibrating, "first boot: this shell has no calibration yet"};
  return {BootState::calibration_needed, "no calibration has been made for this shell yet"};
}

Result<LoadedCalibration> load_active_calibration(store::Store& store, const Board& board, const std::string& shell) {
  auto active = store.active_calibration(shell);
  if (!active) return active.error();
  if (!*active) return make_error(fmt::format("shell \"{}\" has no active calibration", shell));
  const store::CalibrationRecord& c = **active;
  if (auto s = store.check_blob(c.lut_hash); !s) return make_error(fmt::format("calibration {}: {}", c.id, s.error().message));
  auto lut = LookupTable::load(store.blob_path(c.lut_hash), {board.name, static_cast<int>(board.cameras.size())});
  if (!lut) return make_error(fmt::format("calibration {}: {}", c.id, lut.error().message));
  LoadedCalibration out;
  out.id = c.id;
  out.folder = c.folder;
  auto projector = calib::read_projector(out.folder / "calibration.json");
  if (!projector) return make_error(fmt::format("calibration {}: {}", c.id, projector.error().message));
  out.projector = std::move(*projector);
  auto surface = read_mesh(out.folder / "surface.ply");
  if (!surface) return make_error(fmt::format("calibration {}: {}", c.id, surface.error().message));
  out.surface = std::move(*surface);
  out.lut = std::make_shared<const LookupTable>(std::move(*lut));
  return out;
}

struct TrainingMode::Impl {
  // Declared first, so destroyed last: the threads below use these until they are joined.
  SteadyClock clock;
  std::mutex mutex;
  std::deque<sense::TouchEvent> touches;        // from the fusion thread
  std::vector<sense::TouchEvent> active;        // the newest live touches
  std::vector<patient::PatientEvent> answered;  // from the patient, on the main thread
  std::map<uint32_t, Nanoseconds> down_at;      // when each live touch came down (the ripple)
  std::vector<store::EventRecord> unsaved;      // records a failed write keeps for the next step
  std::deque<std::pair<Nanoseconds, double>> recent;  // (when, latency ms) of the last 10 s of frame sets
  TrainingStats stats;
  DeviceSet* devices = nullptr;
  store::Store* store = nullptr;
  std::string shell;
  int64_t session = 0;
  render::FittedHead fitted;
  std::shared_ptr<const LookupTable> lut;
  std::unique_ptr<patient::Speech> speech;
  std::unique_ptr<patient::WavSink> audio;
  EventBus<patient::PatientEvent> patient_bus;
  std::unique_ptr<patient::Patient> patient;
  Latest<render::SceneState> scene;
  std::vector<CameraSource*> cameras;
  bool cameras_started = false, ir_on = false, render_failed = false;
  std::function<void(const store::EventRecord&)> on_event;
  // The accuracy test's target, and the touches seen while it is shown.
  std::optional<Eigen::Vector2d> target;
  cv::Mat cover;  // shown instead of the face and the target when set (the setup code)
  std::vector<ProbeTouch> probes;
  // The panel's pictures and the cameras' rates, written by the render and capture threads.
  mutable std::mutex pictures_mutex;
  cv::Mat projector_picture;
  std::vector<cv::Mat> camera_pictures;
  std::vector<Nanoseconds> camera_picture_at;
  Nanoseconds projector_picture_at = 0;
  std::unique_ptr<std::atomic<uint64_t>[]> camera_frames;
  std::vector<uint64_t> camera_frames_reported;
  Nanoseconds health_at = 0;
  // The last utterance, for the panel's audio.
  mutable std::mutex speech_mutex;
  uint64_t speech_count = 0;
  std::string speech_wav;
  // A change from the panel, published now and stored with the next step's events.
  void record_now(const std::string& kind, nlohmann::json detail);
  // Last, so destroyed first.
  std::unique_ptr<sense::SensingPipeline> pipeline;
  std::unique_ptr<render::RenderLoop> render;
  bool stopped = false;
};

TrainingMode::TrainingMode(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
TrainingMode::~TrainingMode() { stop(); }

Result<std::unique_ptr<TrainingMode>> TrainingMode::start(const Board& board, DeviceSet& devices, const LoadedCalibration& calibration, store::Store& store,
                                                          const std::string& shell, const TrainingOptions& options) {
  // The mode exists from the start, so that a failure part way stops what had started.
  std::unique_ptr<TrainingMode> mode(new TrainingMode(std::make_unique<Impl>()));
  Impl* impl = mode->impl_.get();
  impl->devices = &devices;
  impl->store = &store;
  impl->shell = shell;
  // The head on the calibrated shell, and its regions in the table.
  auto fitted = render::fit_to_surface(render::generate_default_head(), calibration.surface,
                                       render::face_frame_from_projector(calibration.projector.projector_from_gfx3));
  if (!fitted) return fitted.error();
  impl->fitted = std::move(*fitted);
  auto locator = patient::FaceLocator::create(impl->fitted.content);
  if (!locator) return locator.error();
  auto baked = patient::with_regions(*calibration.lut, *locator);
  if (!baked) return baked.error();
  impl->lut = std::make_shared<const LookupTable>(std::move(*baked));
  // The patient, with its voice.
  auto speech = patient::Speech::create();
  if (!speech) return speech.error();
  impl->speech = std::move(*speech);
  impl->audio = std::make_unique<patient::WavSink>(options.audio_folder);
  Impl* self = impl;
  impl->patient_bus.subscribe([self](const patient::PatientEvent& e) { self->answered.push_back(e); });
  impl->on_event = options.on_event;
  patient::PatientOptions patient_options;
  patient_options.blend_s = options.blend_s;
  impl->patient = std::make_unique<patient::Patient>(patient_options, impl->fitted.content, impl->speech.get(),
                                                     options.audio != nullptr ? options.audio : options.audio_folder.empty() ? nullptr : impl->audio.get(),
                                                     &impl->patient_bus);
  // Sensing on the cameras, in IR.
  sense::SensingOptions sensing;
  if (!board.sensing_json.empty()) {
    auto parsed = sense::sensing_options_from_json(nlohmann::json::parse(board.sensing_json), board.source_file.string() + ": sensing");
    if (!parsed) return parsed.error();
    sensing = *parsed;
  }
  auto engine = sense::SensingEngine::create(impl->lut, sensing);
  if (!engine) return engine.error();
  if (auto s = set_ir_mode(devices.gpio_lines(), true); !s) return s.error();
  impl->ir_on = true;
  std::vector<double> rates;
  for (const CameraSource* c : devices.camera_sources()) rates.push_back(c->fps());
  impl->pipeline = std::make_unique<sense::SensingPipeline>(std::move(*engine), [self] { return self->clock.now(); },
                                                           sense::pairing_tolerance(rates));
  impl->pipeline->bus().subscribe([self](const sense::FrameSetResult& r) {
    std::lock_guard lock(self->mutex);
    for (const auto& e : r.events) self->touches.push_back(e);
    self->active = r.active;
    ++self->stats.frame_sets;
    const Nanoseconds now = self->clock.now();
    self->recent.emplace_back(now, static_cast<double>(now - r.timestamp) / 1e6);
    while (!self->recent.empty() && self->recent.front().first < now - 10'000'000'000) self->recent.pop_front();
  });
  impl->cameras = devices.camera_sources();
  if (auto s = start_cameras(impl->cameras); !s) return s.error();
  impl->cameras_started = true;
  std::vector<sense::SensingPipeline::Grabber> grabbers;
  impl->camera_frames = std::make_unique<std::atomic<uint64_t>[]>(impl->cameras.size());
  impl->camera_frames_reported.assign(impl->cameras.size(), 0);
  impl->camera_pictures.resize(impl->cameras.size());
  impl->camera_picture_at.assign(impl->cameras.size(), 0);
  impl->health_at = impl->clock.now();
  // A test hook (sim boards only): "NAME:FROM:TO" unplugs camera NAME from FROM to TO seconds
  // after training starts: its frames are dropped as if it had gone, so that a test can watch
  // the state go degraded and come back.
  struct Unplug {
    std::string camera;
    Nanoseconds from = 0, to = 0;
  };
  std::optional<Unplug> unplug;
  if (const auto hook = sim_test_hook("TOUCHSHELL_TEST_UNPLUG_CAMERA", board.sim.has_value())) {
    std::smatch m;
    const std::string& text = *hook;
    if (std::regex_match(text, m, std::regex(R"(([^:]+):([0-9.]+):([0-9.]+))"))) {
      const Nanoseconds t0 = impl->clock.now();
      unplug = Unplug{m[1], t0 + static_cast<Nanoseconds>(std::stod(m[2]) * 1e9), t0 + static_cast<Nanoseconds>(std::stod(m[3]) * 1e9)};
      logger().warn("TOUCHSHELL_TEST_UNPLUG_CAMERA={}: camera {} will stop delivering for a while", text, unplug->camera);
    }
  }
  for (size_t i = 0; i < impl->cameras.size(); ++i) {
    CameraSource* camera = impl->cameras[i];
    const bool unplugged = unplug && unplug->camera == camera->name();
    const Nanoseconds from = unplug ? unplug->from : 0, to = unplug ? unplug->to : 0;
    grabbers.push_back([camera, self, i, unplugged, from, to]() -> Result<sense::TimedFrame> {
      auto f = camera->next_frame();
      if (!f) return f.error();
      while (unplugged && f->timestamp >= from && f->timestamp < to) {
        f = camera->next_frame();
        if (!f) return f.error();
      }
      self->camera_frames[i]++;
      // A copy for the panel a few times a second, not every frame.
      if (f->timestamp - self->camera_picture_at[i] >= 200'000'000) {
        cv::Mat copy = f->image.clone();
        std::lock_guard lock(self->pictures_mutex);
        self->camera_pictures[i] = std::move(copy);
        self->camera_picture_at[i] = f->timestamp;
      }
      return sense::TimedFrame{std::move(f->image), f->timestamp};
    });
  }
  if (auto s = impl->pipeline->start(std::move(grabbers)); !s) return s.error();
  // The fingers start once the background is learnt.
  if (options.scenario) {
    const double fps = board.cameras.front().fps;
    const Nanoseconds start = impl->clock.now() + static_cast<Nanoseconds>((sensing.background_frames / fps + 0.7) * 1e9);
    if (options.rig == nullptr) return make_error("training: a scenario plays on a sim board only");
    if (auto s = options.rig->set_scenario(*options.scenario, start); !s) return s.error();
  }
  // The face, on its own render thread, into the projector.
  render::SceneState first;
  impl->scene.set(first);
  const double refresh = board.projectors.empty() ? 60.0 : board.projectors.front().refresh_hz;
  impl->render = std::make_unique<render::RenderLoop>(
      refresh, render::scene_draw_step(impl->scene),
      render::present_by_readback([self](const cv::Mat& bgr) {
        const Nanoseconds now = self->clock.now();
        if (now - self->projector_picture_at >= 100'000'000) {  // the panel's copy, 10 a second at most
          cv::Mat copy = bgr.clone();
          std::lock_guard lock(self->pictures_mutex);
          self->projector_picture = std::move(copy);
          self->projector_picture_at = now;
        }
        return self->devices->projector().show(bgr);  // a monochrome one (the sim's) takes the grey itself
      }),
      render::PacingClock{[self] { return self->clock.now(); }, [self](Nanoseconds t) { self->clock.sleep_until(t); }});
  const render::HeadContent& head = impl->fitted.content;
  if (auto s = impl->render->start({calibration.projector.model, calibration.projector.projector_from_gfx3},
                                   [&head](render::ProjectorRenderer& r) { return r.set_content(head); });
      !s) {
    return s.error();
  }
  auto session = store.begin_session(shell, store::wall_now());
  if (!session) return session.error();
  impl->session = *session;
  logger().info("training mode: session {} on shell '{}', calibration {}", impl->session, shell, calibration.id);
  return mode;
}

Status TrainingMode::step() {
  Impl& m = *impl_;
  std::deque<sense::TouchEvent> touches;
  std::vector<sense::TouchEvent> active;
  {
    std::lock_guard lock(m.mutex);
    touches.swap(m.touches);
    active = m.active;
  }
  const Nanoseconds now = m.clock.now();
  const char* mode = patient::to_string(m.patient->findings().mode);
  std::vector<store::EventRecord> records = std::move(m.unsaved);
  m.unsaved.clear();
  const size_t first_new = records.size();  // the ones before were published already
  for (const sense::TouchEvent& e : touches) {
    const auto region = static_cast<patient::Region>(e.region);
    const patient::TouchPhase phase = e.phase == sense::TouchPhase::down ? patient::TouchPhase::down
                                      : e.phase == sense::TouchPhase::up ? patient::TouchPhase::up
                                                                         : patient::TouchPhase::move;
    if (m.target) {  // the accuracy test's: not the patient's, and not the session's
      if (e.phase == sense::TouchPhase::down) m.probes.push_back({e.timestamp, e.pro2.cast<double>(), e.gfx3});
      continue;
    }
    m.patient->touch({e.id, phase, e.timestamp, e.gfx3, region});
    if (e.phase == sense::TouchPhase::down) m.down_at[e.id] = e.timestamp;
    if (e.phase == sense::TouchPhase::up) m.down_at.erase(e.id);
    if (e.phase == sense::TouchPhase::move) continue;  // downs and ups are the session's record
    if (e.phase == sense::TouchPhase::down) ++m.stats.touches;
    records.push_back({0, m.session, store::wall_now(), "touch", patient::region_id(region), mode,
                       {{"id", e.id}, {"phase", sense::to_string(e.phase)}, {"pro2", {e.pro2.x(), e.pro2.y()}}}});
  }
  m.patient->tick(now);
  for (const patient::PatientEvent& e : m.answered) {
    if (e.kind == patient::PatientEvent::Kind::mode_changed) continue;  // set_findings() records it, with the findings
    nlohmann::json detail = {{"text", e.text}, {"reason", e.reason}};
    if (e.stimulus > 0) detail["stimulus"] = e.stimulus;  // touches at once share it, and so does their answer
    if (e.kind == patient::PatientEvent::Kind::touched) detail["side"] = e.side > 0 ? "left" : e.side < 0 ? "right" : "midline";
    if (e.kind == patient::PatientEvent::Kind::response_started) {
      ++m.stats.answers;
      if (const patient::Utterance* u = m.patient->utterance(); u != nullptr) {
        std::string wav = patient::wav_bytes(*u);
        std::lock_guard lock(m.speech_mutex);
        m.speech_wav = std::move(wav);
        detail["speech_id"] = ++m.speech_count;
      }
    }
    records.push_back({0, m.session, store::wall_now(), patient::to_string(e.kind), patient::region_id(e.region), mode, detail});
  }
  m.answered.clear();
  // The newest face and touches for the render thread, before anything can fail.
  render::SceneState scene;
  scene.weights = m.patient->weights(now);
  for (const auto& t : active) {
    const auto down = m.down_at.find(t.id);
    scene.touches.push_back({t.gfx3, 14, down == m.down_at.end() ? 0.0 : static_cast<double>(now - down->second) / 1e9});
  }
  scene.ripple = true;
  if (m.target) {
    scene.screen = render::Screen::target;
    scene.target_pro2 = *m.target;
  }
  if (!m.cover.empty()) {
    scene.screen = render::Screen::image;
    scene.image = m.cover;
  }
  m.scene.set(std::move(scene));
  const render::RenderCounters rc = m.render->counters();
  m.stats.rendered = rc.frames;
  m.stats.late_frames = rc.late;
  if (!m.render->last_error().empty() && !m.render_failed) {
    m.render_failed = true;  // said once: the render thread has stopped
    logger().error("render: {}; the projector shows the last frame", m.render->last_error());
  }
  if (m.on_event) {
    for (size_t i = first_new; i < records.size(); ++i) m.on_event(records[i]);
  }
  if (!records.empty()) {
    if (auto s = m.store->add_events(m.session, records); !s) {
      m.unsaved = std::move(records);  // kept for the next step
      return s;
    }
  }
  return {};
}

void TrainingMode::stop() {
  if (!impl_ || impl_->stopped) return;
  Impl& m = *impl_;
  m.stopped = true;
  if (m.render) m.render->stop();
  // The capture threads end first (each returns within a frame), then the cameras stop: a
  // camera is used from one thread at a time, and a V4L2 camera stopped under a capture
  // thread in next_frame() unmaps the buffer that thread reads (it corrupted the heap on
  // board/sim-v4l2).
  if (m.pipeline) {
    m.pipeline->stop();
    const auto latency = m.pipeline->latency();
    m.stats.latency_p50_ms = latency.p50_ms;
    m.stats.latency_p99_ms = latency.p99_ms;
  }
  if (m.cameras_started) {
    for (CameraSource* c : m.cameras) c->stop();
  }
  if (m.session != 0) {
    if (!m.unsaved.empty()) {
      if (auto s = m.store->add_events(m.session, m.unsaved); !s) logger().error("{} ({} events lost)", s.error().message, m.unsaved.size());
    }
    if (auto s = m.store->end_session(m.session, store::wall_now()); !s) logger().error("{}", s.error().message);
  }
  if (m.ir_on) {
    if (auto s = set_ir_mode(m.devices->gpio_lines(), false); !s) logger().error("{}", s.error().message);  // safe levels
  }
  logger().info("training stopped: {} frame sets, {} touches, {} answers, {} frames drawn ({} late), sensing latency p50 {:.1f} ms p99 {:.1f} ms",
                m.stats.frame_sets, m.stats.touches, m.stats.answers, m.stats.rendered, m.stats.late_frames, m.stats.latency_p50_ms, m.stats.latency_p99_ms);
}

void TrainingMode::Impl::record_now(const std::string& kind, nlohmann::json detail) {
  store::EventRecord r{0, session, store::wall_now(), kind, "none", patient::to_string(patient->findings().mode), std::move(detail)};
  if (on_event) on_event(r);
  unsaved.push_back(std::move(r));  // stored with the next step's
}

Status TrainingMode::set_findings(const patient::Findings& findings, std::optional<double> blend_s) {
  Impl& m = *impl_;
  if (auto s = m.patient->set_findings(findings, m.clock.now(), blend_s); !s) return s;
  m.record_now("mode_change", {{"findings", patient::to_json(findings)}});
  return {};
}

const patient::Findings& TrainingMode::findings() const { return impl_->patient->findings(); }

Status TrainingMode::respond_action(const std::string& name) {
  Impl& m = *impl_;
  const auto action = patient::action_from_string(name);
  if (!action) return make_error(fmt::format("no action '{}'", name));
  if (auto s = m.patient->act(*action, m.clock.now()); !s) return s;
  m.record_now("manual", {{"action", name}});
  return {};
}

Status TrainingMode::respond_line(const std::string& line) {
  Impl& m = *impl_;
  if (auto s = m.patient->say(line, m.clock.now()); !s) return s;
  m.record_now("manual", {{"line", line}});
  return {};
}

Status TrainingMode::respond_command(const std::string& name) {
  Impl& m = *impl_;
  const auto command = patient::exam_command_from_id(name);
  if (!command) return make_error(fmt::format("no exam command '{}'", name));
  return m.patient->command(*command, m.clock.now());  // the patient's command event is the session's record
}

Status TrainingMode::say_text(const std::string& text, const std::string& by) {
  Impl& m = *impl_;
  if (auto s = m.patient->say_text(text, by, m.clock.now()); !s) return s;
  m.record_now("say", {{"text", text}, {"by", by}});
  return {};
}

void TrainingMode::set_lines(patient::PatientLines lines) { impl_->patient->set_lines(std::move(lines)); }
const patient::PatientLines& TrainingMode::lines() const { return impl_->patient->lines(); }
void TrainingMode::record(const std::string& kind, nlohmann::json detail) { impl_->record_now(kind, std::move(detail)); }
int64_t TrainingMode::session() const { return impl_->session; }
const LookupTable& TrainingMode::lookup_table() const { return *impl_->lut; }

void TrainingMode::set_idle_life(bool on) { impl_->patient->set_idle_life(on); }

Status TrainingMode::look_at(std::optional<Eigen::Vector2d> pro2) {
  Impl& m = *impl_;
  if (!pro2) {
    m.patient->look_at(std::nullopt, m.clock.now());
    return {};
  }
  const auto sample = m.lut->projector(static_cast<int>(std::lround(pro2->x())), static_cast<int>(std::lround(pro2->y())));
  if (!sample) return make_error(fmt::format("projector pixel ({:.0f}, {:.0f}) lights no point of the shell", pro2->x(), pro2->y()));
  m.patient->look_at(sample->gfx3, m.clock.now());
  return {};
}

bool TrainingMode::speaking() const { return impl_->patient->speaking(impl_->clock.now()); }

std::optional<std::pair<uint64_t, std::string>> TrainingMode::latest_speech() const {
  std::lock_guard lock(impl_->speech_mutex);
  if (impl_->speech_count == 0) return std::nullopt;
  return std::pair{impl_->speech_count, impl_->speech_wav};
}

void TrainingMode::show_cover(cv::Mat picture) { impl_->cover = std::move(picture); }

void TrainingMode::show_target(std::optional<Eigen::Vector2d> pro2) {
  impl_->target = pro2;
  impl_->probes.clear();
}

std::vector<ProbeTouch> TrainingMode::take_probe_touches() {
  std::vector<ProbeTouch> out;
  out.swap(impl_->probes);
  return out;
}

cv::Mat TrainingMode::projector_picture() const {
  std::lock_guard lock(impl_->pictures_mutex);
  return impl_->projector_picture;
}

cv::Mat TrainingMode::camera_picture(size_t camera) const {
  std::lock_guard lock(impl_->pictures_mutex);
  return camera < impl_->camera_pictures.size() ? impl_->camera_pictures[camera] : cv::Mat();
}

std::vector<CameraHealth> TrainingMode::camera_health() {
  Impl& m = *impl_;
  const Nanoseconds now = m.clock.now();
  const double seconds = std::max(1e-3, static_cast<double>(now - m.health_at) / 1e9);
  m.health_at = now;
  std::vector<CameraHealth> out;
  for (size_t i = 0; i < m.cameras.size(); ++i) {
    const uint64_t frames = m.camera_frames[i].load();
    out.push_back({m.cameras[i]->name(), static_cast<double>(frames - m.camera_frames_reported[i]) / seconds, frames});
    m.camera_frames_reported[i] = frames;
  }
  return out;
}

TrainingStats TrainingMode::stats() const {
  std::vector<double> latencies;
  TrainingStats stats;
  double span_s = 0;
  {
    std::lock_guard lock(impl_->mutex);
    stats = impl_->stats;
    for (const auto& [t, ms] : impl_->recent) latencies.push_back(ms);
    if (impl_->recent.size() > 1) span_s = static_cast<double>(impl_->recent.back().first - impl_->recent.front().first) / 1e9;
  }
  if (span_s > 0) stats.recent_fps = static_cast<double>(latencies.size() - 1) / span_s;
  const sense::LatencyStats recent = sense::latency_stats(std::move(latencies));
  stats.recent_p50_ms = recent.p50_ms;
  stats.recent_p99_ms = recent.p99_ms;
  if (impl_->pipeline) {
    const sense::LatencyStats spread = impl_->pipeline->set_spread();
    stats.set_spread_p50_ms = spread.p50_ms;
    stats.set_spread_p99_ms = spread.p99_ms;
  }
  return stats;
}

}  // namespace touchshell::app
