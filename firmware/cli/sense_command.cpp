// touchshell eval touch (the reverse-touch protocol on a sim board) and touchshell bench sense
// (sensing per frame set against the straightforward OpenCV baseline).
#include <fmt/format.h>

#include <atomic>
#include <iostream>
#include <mutex>

#include <chrono>
#include <csignal>
#include <fstream>
#include <thread>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "board_devices.h"
#include "commands.h"
#include "touchshell/core/atomic_file.h"
#include "touchshell/core/board.h"
#include "touchshell/devices/ir_mode.h"
#include "touchshell/eval/calibration_eval.h"
#include "touchshell/eval/frame_set_timing.h"
#include "touchshell/eval/touch_eval.h"
#include "touchshell/sense/pipeline.h"
#include "touchshell/sense/tuio.h"
#include "touchshell/sim/rig.h"
#include "touchshell/sim/scenario.h"

namespace touchshell::cli {
namespace {

struct EvalTouchOptions {
  std::string board, calibration, out;
  int targets = 600;
  uint64_t seed = 1;
  double aim_noise_mm = 0;
  int hover_spots = 200;
  int drag_trials = 20;
};

// A sim board's rig in IR mode (sensing's lighting), on a stepped clock.
Result<std::unique_ptr<sim::Rig>> ir_rig(const Board& board, Clock& clock) {
  auto rig = sim::Rig::create(board, clock);
  if (!rig) return rig.error();
  if (auto s = set_ir_mode((*rig)->gpio_lines(), true); !s) return s.error();
  return rig;
}

// The board at `path`, which must be a sim board (`purpose` says why); null after printing
// the problem, with `exit_code` set.
std::optional<Board> sim_board(const std::string& path, const char* purpose, int& exit_code) {
  auto board = load_board(path);
  if (!board) {
    fmt::print(stderr, "{}\n", board.error().message);
    exit_code = kExitFailure;
    return std::nullopt;
  }
  if (!board->sim) {
    fmt::print(stderr, "{}: {}\n", path, purpose);
    exit_code = kExitUsage;
    return std::nullopt;
  }
  return std::move(*board);
}

// The calibration folder's lookup table, checked against the board.
Result<LookupTable> calibrated_table(const Board& board, const std::string& board_path, const std::string& dir) {
  auto lut = LookupTable::load(std::filesystem::path(dir) / "lut.bin", {board.name, static_cast<int>(board.cameras.size())});
  if (!lut) return make_error(fmt::format("{} (run touchshell calibrate --board {} --out {} first)", lut.error().message, board_path, dir));
  return lut;
}

// The board's sensing settings over the defaults.
Result<sense::SensingOptions> sensing_options_of(const Board& board) {
  if (board.sensing_json.empty()) return sense::SensingOptions{};
  return sense::sensing_options_from_json(nlohmann::json::parse(board.sensing_json), board.source_file.string() + ": sensing");
}

int eval_touch(const EvalTouchOptions& o) {
  int exit_code = kExitOk;
  auto board = sim_board(o.board, "eval touch needs a sim board here (on hardware a person touches the targets; the panel drives that)",
                         exit_code);
  if (!board) return exit_code;
  auto lut = calibrated_table(*board, o.board, o.calibration);
  if (print_if_failed(lut)) return kExitFailure;
  SteppedClock clock;
  auto rig = ir_rig(*board, clock);
  if (print_if_failed(rig)) return kExitFailure;
  eval::TouchEvalOptions options;
  options.targets = o.targets;
  options.seed = o.seed;
  options.aim_noise_mm = o.aim_noise_mm;
  options.hover_spots = o.hover_spots;
  options.drag_trials = o.drag_trials;
  auto sensing = sensing_options_of(*board);
  if (print_if_failed(sensing)) return kExitFailure;
  options.sensing = *sensing;
  const auto start = std::chrono::steady_clock::now();
  auto result = eval::evaluate_touch(**rig, std::make_shared<const LookupTable>(std::move(*lut)), options,
                                     [start](const std::string& step, int done, int total) {
                                       const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
                                       fmt::print(stderr, "\r[{:6.1f} s] {:<20} {:4}/{:<4}", s, step, done, total);
                                       if (done == total) fmt::print(stderr, "\n");
                                     });
  fmt::print(stderr, "\n");
  if (print_if_failed(result)) return kExitFailure;
  nlohmann::json& r = result->report;
  r["board"] = board->name;
  r["calibration"] = o.calibration;
  r["seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const std::filesystem::path out(o.out);
  std::error_code ec;
  std::filesystem::create_directories(out, ec);
  if (ec) {
    fmt::print(stderr, "{}: cannot create the folder: {}\n", out.string(), ec.message());
    return kExitFailure;
  }
  if (auto s = write_file_atomically(out / "eval.json", r.dump(2) + "\n"); print_if_failed(s)) return kExitFailure;
  std::vector<uint8_t> png;
  if (!cv::imencode(".png", result->picture, png)) {
    fmt::print(stderr, "{}: cannot encode the picture\n", (out / "eval_touch.png").string());
    return kExitFailure;
  }
  if (auto s = write_file_atomically(out / "eval_touch.png", std::string(png.begin(), png.end())); print_if_failed(s)) return kExitFailure;
  fmt::print("{} targets: recall {:.2f} %, PRO2 error mean {:.2f} px (p95 {:.2f}), GFX3 error mean {:.2f} mm (p95 {:.2f})\n",
             r["targets"].get<int>(), 100 * r["recall"].get<double>(), r["pro2_px"].value("mean", 0.0), r["pro2_px"].value("p95", 0.0),
             r["gfx3_mm"].value("mean", 0.0), r["gfx3_mm"].value("p95", 0.0));
  fmt::print("false touches: hovering 5 mm {:.2f} %, 10 mm {:.2f} %, palm at 20 mm {:.2f} %\n",
             100 * r["hover_false_touch_rate"]["5mm"].get<double>(), 100 * r["hover_false_touch_rate"]["10mm"].get<double>(),
             100 * r["hover_false_touch_rate"]["palm_20mm"].get<double>());
  fmt::print("five fingers: all detected in {:.2f} % of frames, {} ID switches; latency p50 {:.2f} ms, p99 {:.2f} ms\n",
             100 * r["multitouch_all_detected_rate"].get<double>(), r["id_switches"].get<int>(), r["latency_ms"]["p50"].get<double>(),
             r["latency_ms"]["p99"].get<double>());
  fmt::print("wrote {} and {}\n", (out / "eval.json").string(), (out / "eval_touch.png").string());
  return kExitOk;
}

struct BenchSenseOptions {
  std::string board;
  int runs = 400;
};

nlohmann::json timing(const std::vector<double>& ms) {
  std::vector<double> sorted = ms;
  std::sort(sorted.begin(), sorted.end());
  return {{"median", median_of(ms)}, {"p10", sorted[sorted.size() / 10]}, {"p90", sorted[sorted.size() * 9 / 10]}, {"runs", ms.size()}};
}

int bench_sense(const BenchSenseOptions& o) {
  int exit_code = kExitOk;
  auto board = sim_board(o.board, "bench sense needs a sim board (it renders its frames)", exit_code);
  if (!board) return exit_code;
  if (o.runs < 10) {
    fmt::print(stderr, "bench sense: --runs must be at least 10\n");
    return kExitUsage;
  }
  SteppedClock clock;
  auto rig = ir_rig(*board, clock);
  if (print_if_failed(rig)) return kExitFailure;
  // The true table: a benchmark, like a test, may read the truth; it times sensing alone.
  auto lut = eval::true_lookup_table((*rig)->truth(), board->name);
  if (print_if_failed(lut)) return kExitFailure;
  auto engine = sense::SensingEngine::create(std::make_shared<const LookupTable>(std::move(*lut)), {});
  if (print_if_failed(engine)) return kExitFailure;
  const size_t cameras = (*rig)->camera_count();
  std::vector<std::vector<cv::Mat>> background(cameras);
  for (uint64_t k = 0; k < 8; ++k) {
    for (size_t c = 0; c < cameras; ++c) background[c].push_back((*rig)->render(c, 0, 100 + k));
  }
  if (auto s = engine->learn_background(background); print_if_failed(s)) return kExitFailure;
  // Three fingers in contact and one hovering 5 mm above the shell.
  sim::Scenario scenario;
  for (const auto& [spot, height] : {std::pair{"left_cheek", 0.0}, {"right_cheek", 0.0}, {"forehead", 0.0}, {"chin", 5.0}}) {
    scenario.actors.push_back({spot, sim::ActorKind::finger, false, {{0.0, sim::SpotTarget{spot}, height}, {10.0, std::nullopt, std::nullopt}}});
  }
  if (auto s = (*rig)->set_scenario(scenario, 0); !s) {
    fmt::print(stderr, "{}: {}\n", o.board, s.error().message);
    return kExitFailure;
  }
  constexpr int kFrameSets = 8;  // different noise each
  std::vector<std::vector<cv::Mat>> sets(kFrameSets);
  for (int k = 0; k < kFrameSets; ++k) {
    for (size_t c = 0; c < cameras; ++c) sets[static_cast<size_t>(k)].push_back((*rig)->render(c, 100'000'000, 1000 + static_cast<uint64_t>(k)));
  }
  std::vector<cv::Mat> means;
  for (size_t c = 0; c < cameras; ++c) {
    cv::Mat mean;
    cv::Mat sum = cv::Mat::zeros(background[c][0].size(), CV_32F);
    for (const auto& f : background[c]) cv::accumulate(f, sum);
    sum.convertTo(mean, CV_8U, 1.0 / static_cast<double>(background[c].size()));
    means.push_back(mean);
  }
  // Ours on one thread, as the budget is stated, against both baselines a user would pick:
  // OpenCV on one thread, and OpenCV with the threads it takes by itself (its connected
  // components spread over every core).
  const int opencv_threads = cv::getNumThreads();
  using Clock = std::chrono::steady_clock;
  std::vector<double> ours, baseline, baseline_threaded;
  size_t touches = 0, rejected_hovers = 0;
  const auto run_baseline = [&](const std::vector<cv::Mat>& frames) {
    int components = 0;
    for (size_t c = 0; c < cameras; ++c) {
      cv::Mat diff, mask, labels, stats, centroids;
      cv::absdiff(frames[c], means[c], diff);
      cv::threshold(diff, mask, 10, 255, cv::THRESH_BINARY);
      components += cv::connectedComponentsWithStats(mask, labels, stats, centroids, 8, CV_32S);
    }
    return components;
  };
  const auto elapsed_ms = [](Clock::time_point from, Clock::time_point to) {
    return std::chrono::duration<double, std::milli>(to - from).count();
  };
  // Interleaved, so that all three see the same machine: these VMs' speed drifts over minutes.
  for (int run = 0; run < o.runs; ++run) {
    const auto& frames = sets[static_cast<size_t>(run % kFrameSets)];
    cv::setNumThreads(1);
    const auto t0 = Clock::now();
    auto r = engine->process(frames, (run + 1) * 16'666'667LL);
    const auto t1 = Clock::now();
    if (print_if_failed(r)) return kExitFailure;
    touches = r->fusion.touches.size();
    rejected_hovers = static_cast<size_t>(std::count_if(r->fusion.rejected.begin(), r->fusion.rejected.end(), [](const auto& t) { return t.hover; }));
    const auto t2 = Clock::now();
    const int components = run_baseline(frames);
    const auto t3 = Clock::now();
    // The thread pool is woken by an untimed pass first: its start is not the baseline's work.
    cv::setNumThreads(opencv_threads);
    const int warm = run_baseline(frames);
    const auto t4 = Clock::now();
    const int threaded = run_baseline(frames);
    const auto t5 = Clock::now();
    // Keeps the baselines' work observable, and both must find the same blobs.
    if (components < 0 || threaded != components || warm != components) return kExitFailure;
    ours.push_back(elapsed_ms(t0, t1));
    baseline.push_back(elapsed_ms(t2, t3));
    baseline_threaded.push_back(elapsed_ms(t4, t5));
  }
  cv::setNumThreads(opencv_threads);
  const double speedup = median_of(baseline) / median_of(ours);
  // Frame sets of four cameras at 60 fps, 3 ms apart in delivery (a CSI camera and USB ones
  // take different times to hand over a frame) and each frame up to 1 ms later again, read
  // by a reader busy for this run's sensing time per set.
  const auto processing = static_cast<Nanoseconds>(median_of(ours) * 1e6);
  nlohmann::json frame_sets = nlohmann::json::array();
  for (const auto& [name, triggered, phase_ms, drift_ppm, jitter_us] :
       {std::tuple{"free running, started together", false, 0.5, 20.0, 0.0},
        std::tuple{"free running, phases 0-12 ms apart", false, 12.0, 20.0, 0.0},
        std::tuple{"triggered", true, 0.0, 0.0, 20.0}}) {
    SimCameraTiming t;
    t.phase_spread_ms = phase_ms;
    t.drift_ppm = drift_ppm;
    t.trigger_jitter_us = jitter_us;
    t.delivery_skew_ms = 3;
    t.delivery_jitter_ms = 1;
    eval::FrameSetTimingOptions fo;
    fo.processing = processing;
    fo.triggered = triggered;
    const eval::FrameSetTiming r = eval::measure_frame_set_timing(t, fo);
    const auto stats = [](const sense::LatencyStats& l) {
      return nlohmann::json{{"median", l.p50_ms}, {"p99", l.p99_ms}, {"max", l.max_ms}, {"sets", l.samples}};
    };
    frame_sets.push_back({{"cameras", name},
                          {"phase_spread_ms", phase_ms},
                          {"drift_ppm", drift_ppm},
                          {"trigger_jitter_us", jitter_us},
                          {"delivery_skew_ms", t.delivery_skew_ms},
                          {"delivery_jitter_ms", t.delivery_jitter_ms},
                          {"spread_by_capture_time_ms", stats(r.by_capture_time)},
                          {"sets_missing_a_camera_by_capture_time", r.sets_missing_a_camera},
                          {"spread_by_arrival_ms", stats(r.by_arrival)}});
  }
  const ImageSize size = board->cameras.front().resolution;
  nlohmann::json out = {
      {"board", board->name},
      {"cameras", cameras},
      {"resolution", fmt::format("{}x{}", size.width, size.height)},
      {"scene", "three fingers in contact, one hovering 5 mm above"},
      {"touches", touches},
      {"hovers_rejected", rejected_hovers},
      {"frame_set_ms", timing(ours)},
      {"frame_set_measures", "segmentation of every camera, projection, fusion and tracking, one thread"},
      {"baseline_opencv_ms", timing(baseline)},
      {"baseline_measures", "absdiff, threshold and connectedComponentsWithStats of every camera, one thread"},
      {"speedup", speedup},
      {"baseline_opencv_threaded_ms", timing(baseline_threaded)},
      {"baseline_threaded_measures", fmt::format("the same on OpenCV's own {} threads", opencv_threads)},
      {"opencv_threads", opencv_threads},
      {"speedup_over_threaded", median_of(baseline_threaded) / median_of(ours)},
      {"frame_sets", frame_sets},
      {"frame_sets_measure", "time between the first and last capture of a set's frames, 600 sets (10 s), the sim cameras' clocks "
                             "replayed in arrival order; by capture time is what sensing does"},
  };
  fmt::print("{}\n", out.dump(2));
  if (touches != 3 || rejected_hovers < 1) {
    fmt::print(stderr, "bench sense: expected 3 touches and the hover rejected, sensed {} touches and {} rejected hovers\n", touches,
               rejected_hovers);
    return kExitFailure;
  }
  return kExitOk;
}

struct SenseOptions {
  std::string board, calibration, scenario, events, tuio, tuio_version;
  double seconds = 0;
};

std::atomic<bool> g_stop{false};

// Live sensing on a board's cameras: the rig's, real or replayed ones, in real time, one capture thread each,
// the fusion thread, and the bus's subscribers: events as JSON lines and TUIO.
int sense_live(const SenseOptions& o) {
  auto board = load_board(o.board);
  if (print_if_failed(board)) return kExitFailure;
  if (!board->sim && !o.scenario.empty()) {
    fmt::print(stderr, "{}: --scenario plays on sim boards only (this board's cameras are real or replayed)\n", o.board);
    return kExitUsage;
  }
  auto lut = calibrated_table(*board, o.board, o.calibration);
  if (print_if_failed(lut)) return kExitFailure;
  std::optional<sim::Scenario> scenario;
  if (!o.scenario.empty()) {
    auto loaded = sim::load_scenario(o.scenario);
    if (print_if_failed(loaded)) return kExitFailure;
    scenario = std::move(*loaded);
  }
  auto parsed = sensing_options_of(*board);
  if (print_if_failed(parsed)) return kExitFailure;
  const sense::SensingOptions options = *parsed;
  // TUIO: the board's target, or --tuio host:port.
  TuioConfig tuio = board->tuio;
  if (!o.tuio.empty()) {
    const auto colon = o.tuio.rfind(':');
    int port = 0;
    try {
      port = colon == std::string::npos ? 0 : std::stoi(o.tuio.substr(colon + 1));
    } catch (const std::exception&) {
    }
    if (colon == std::string::npos || colon == 0 || port < 1 || port > 65535) {
      fmt::print(stderr, "--tuio {}: expected HOST:PORT, for example 127.0.0.1:3333\n", o.tuio);
      return kExitUsage;
    }
    tuio = {true, o.tuio.substr(0, colon), port, tuio.version};
  }
  if (!o.tuio_version.empty()) tuio.version = o.tuio_version;
  auto table = std::make_shared<const LookupTable>(std::move(*lut));
  std::unique_ptr<sense::TuioSender> sender;
  if (tuio.enabled) {
    auto opened = sense::TuioSender::open(tuio.host, tuio.port,
                                          {tuio.version, "touchshell", table->projector_size(), sense::TuioSpace::for_table(*table)});
    if (print_if_failed(opened)) return kExitFailure;
    sender = std::move(*opened);
  }
  // The devices: the rig on a sim board, the real (or replayed) cameras otherwise.
  SteadyClock clock;
  auto opened = open_capture_devices(*board, clock);
  if (print_if_failed(opened)) return kExitFailure;
  DeviceSet* devices = opened->devices.get();
  sim::Rig* rig = opened->rig;
  auto engine = sense::SensingEngine::create(table, options);
  if (print_if_failed(engine)) return kExitFailure;
  // The scenario starts once the background is learnt (background_frames at the cameras'
  // rate, and a margin).
  const double fps = board->cameras.front().fps;
  const Nanoseconds start = clock.now() + static_cast<Nanoseconds>((options.background_frames / fps + 0.5) * 1e9);
  if (scenario) {
    if (auto s = rig->set_scenario(*scenario, start); !s) {
      fmt::print(stderr, "{}: {}\n", o.scenario, s.error().message);
      return kExitFailure;
    }
  }
  std::ofstream events_file;
  if (!o.events.empty()) {
    events_file.open(o.events);
    if (!events_file) {
      fmt::print(stderr, "{}: cannot write the events\n", o.events);
      return kExitFailure;
    }
  }
  std::ostream& events = o.events.empty() ? std::cout : events_file;
  std::mutex out_mutex;
  std::string tuio_error;
  std::vector<double> rates;
  for (const auto& c : board->cameras) rates.push_back(c.fps);
  sense::SensingPipeline pipeline(std::move(*engine), [&] { return clock.now(); }, sense::pairing_tolerance(rates));
  pipeline.bus().subscribe([&](const sense::FrameSetResult& r) {
    std::lock_guard lock(out_mutex);
    for (const auto& e : r.events) {
      events << nlohmann::json{{"t_s", static_cast<double>(r.timestamp - start) * 1e-9}, {"id", e.id}, {"phase", sense::to_string(e.phase)},
                               {"pro2", {e.pro2.x(), e.pro2.y()}}, {"gfx3", {e.gfx3.x(), e.gfx3.y(), e.gfx3.z()}},
                               {"region", e.region}, {"area_mm2", e.area_mm2}, {"confidence", e.confidence}, {"cameras", e.cameras}}
                    .dump()
             << "\n";
    }
    events.flush();
  });
  if (sender) {
    pipeline.bus().subscribe([&](const sense::FrameSetResult& r) {
      if (auto s = sender->send(r.active, r.timestamp); !s) {
        std::lock_guard lock(out_mutex);
        if (tuio_error.empty()) fmt::print(stderr, "{}\n", s.error().message);
        tuio_error = s.error().message;
      }
    });
  }
  const std::vector<CameraSource*> cameras = devices->camera_sources();
  if (auto s = start_cameras(cameras); print_if_failed(s)) return kExitFailure;
  std::vector<sense::SensingPipeline::Grabber> grabbers;
  for (CameraSource* camera : cameras) {
    grabbers.push_back([camera]() -> Result<sense::TimedFrame> {
      auto f = camera->next_frame();
      if (!f) return f.error();
      return sense::TimedFrame{std::move(f->image), f->timestamp};
    });
  }
  if (auto s = pipeline.start(std::move(grabbers)); print_if_failed(s)) return kExitFailure;
  const double run_s = o.seconds > 0 ? o.seconds : (scenario ? scenario->duration_s() + 0.5 : 0);
  fmt::print(stderr, "sensing on {} with {}{}; {}\n", board->name, (std::filesystem::path(o.calibration) / "lut.bin").string(),
             sender ? fmt::format(", TUIO {} to {}:{}", tuio.version, tuio.host, tuio.port) : std::string(),
             run_s > 0 ? fmt::format("for {:.1f} s after the background", run_s) : std::string("until interrupted (Ctrl-C)"));
  std::signal(SIGINT, [](int) { g_stop = true; });
  std::signal(SIGTERM, [](int) { g_stop = true; });
  const Nanoseconds end = start + static_cast<Nanoseconds>(run_s * 1e9);
  while (!g_stop && (run_s <= 0 || clock.now() < end)) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  for (CameraSource* camera : cameras) camera->stop();
  pipeline.stop();
  if (auto s = set_ir_mode(devices->gpio_lines(), false); !s) fmt::print(stderr, "{}\n", s.error().message);  // safe levels
  const auto latency = pipeline.latency();
  const auto counters = pipeline.counters();
  const auto spread = pipeline.set_spread();
  fmt::print(stderr, "{} frame sets, {} frames dropped, latency p50 {:.2f} ms, p99 {:.2f} ms, set spread p50 {:.2f} ms, p99 {:.2f} ms{}\n",
             counters.frame_sets, counters.frames_dropped, latency.p50_ms, latency.p99_ms, spread.p50_ms, spread.p99_ms,
             pipeline.last_error().empty() ? std::string() : "; last error: " + pipeline.last_error());
  return counters.processing_errors == 0 && tuio_error.empty() ? kExitOk : kExitFailure;
}

}  // namespace

void add_sense_commands(CLI::App& app, int& result) {
  CLI::App* eval = app.get_subcommand("eval");  // made by add_calibrate_commands
  auto et = std::make_shared<EvalTouchOptions>();
  CLI::App* touch = eval->add_subcommand(
      "touch", "The reverse-touch test: project targets one at a time, touch each with the sim finger, and measure "
               "what sensing reports; then hovers, a palm and five-finger drags. Writes eval.json and eval_touch.png");
  touch->add_option("--board", et->board, "the sim board the calibration was made on")->required();
  touch->add_option("--calibration", et->calibration, "the calibration folder (lut.bin)")->required();
  touch->add_option("--out", et->out, "the folder for eval.json and eval_touch.png")->required();
  touch->add_option("--targets", et->targets, "at least this many targets, on a grid over the face")->capture_default_str()->check(CLI::Range(1, 100000));
  touch->add_option("--seed", et->seed, "the noise and the random choices")->capture_default_str();
  touch->add_option("--aim-noise-mm", et->aim_noise_mm, "sd of the finger's miss of each target")->capture_default_str()->check(CLI::Range(0.0, 50.0));
  touch->add_option("--hover-spots", et->hover_spots, "spots for the hover and palm tests")->capture_default_str()->check(CLI::Range(1, 100000));
  touch->add_option("--drag-trials", et->drag_trials, "five-finger drags")->capture_default_str()->check(CLI::Range(0, 10000));
  touch->callback([et, &result] { result = eval_touch(*et); });

  auto so = std::make_shared<SenseOptions>();
  CLI::App* live = app.add_subcommand(
      "sense", "Live sensing on a board's cameras (a sim board's rig, real cameras, or a recording made by `touchshell record`): "
               "learns the background, then (sim boards) plays the scenario, and prints touch events as JSON lines and sends TUIO");
  live->add_option("--board", so->board, "the board")->required();
  live->add_option("--calibration", so->calibration, "the calibration folder (lut.bin)")->required();
  live->add_option("--scenario", so->scenario, "fingers and palms to play (docs/scenario.md)");
  live->add_option("--seconds", so->seconds, "how long to sense (default: the scenario's length, or until Ctrl-C)");
  live->add_option("--events", so->events, "write the events here instead of to standard output");
  live->add_option("--tuio", so->tuio, "send TUIO to HOST:PORT (default: the board's tuio section, 127.0.0.1:3333)");
  live->add_option("--tuio-version", so->tuio_version, "1.1 (/tuio/2Dcur and /tuio/3Dcur) or 2.0 (/tuio2/...)")->check(CLI::IsMember({"1.1", "2.0"}));
  live->callback([so, &result] { result = sense_live(*so); });

  CLI::App* bench = app.add_subcommand("bench", "Benchmarks that print JSON");
  bench->require_subcommand(1);
  auto bs = std::make_shared<BenchSenseOptions>();
  CLI::App* sense = bench->add_subcommand(
      "sense", "Sensing per four-camera frame set (three touches, one hover) against the straightforward OpenCV "
               "segmentation, interleaved in the same run; medians in ms");
  sense->add_option("--board", bs->board, "a sim board")->default_str("board/sim")->capture_default_str();
  bs->board = "board/sim";
  sense->add_option("--runs", bs->runs, "frame sets timed")->capture_default_str();
  sense->callback([bs, &result] { result = bench_sense(*bs); });
}

}  // namespace touchshell::cli
