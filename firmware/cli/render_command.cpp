// touchshell render snapshot: the head (or the calibrated surface, a target, the
// calibration-needed screen) drawn through the virtual projector, and, on a sim board, what
// the sim cameras see of it on the shell; touchshell content generate|fit; bench render;
// eval render.
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <thread>

#include "commands.h"
#include "shell_truth.h"
#include "touchshell/calib/calibration_stage2.h"
#include "touchshell/core/board.h"
#include "touchshell/core/mesh_io.h"
#include "touchshell/devices/ir_mode.h"
#include "touchshell/eval/render_eval.h"
#include "touchshell/render/content_fit.h"
#include "touchshell/render/gl_context.h"
#include "touchshell/render/gltf_content.h"
#include "touchshell/render/head_generator.h"
#include "touchshell/render/projector_renderer.h"
#include "touchshell/render/scene.h"
#include "touchshell/sim/rig.h"

namespace touchshell::cli {
namespace {

struct SnapshotOptions {
  std::string board, calibration, out, content, show = "face", pose = "neutral";
  std::vector<std::string> weights;  // name=value
  bool touch_mask = false;
};

int fail(const std::string& message) {
  fmt::print(stderr, "{}\n", message);
  return kExitFailure;
}

// The calibration's projector and scanned surface, and a renderer through that projector on
// an offscreen context of this thread.
struct CalibratedRenderer {
  calib::ProjectorFileEntry projector;
  TriangleMesh surface;
  std::unique_ptr<render::GlContext> context;
  std::unique_ptr<render::ProjectorRenderer> renderer;
};

Result<CalibratedRenderer> load_calibrated_renderer(const std::filesystem::path& dir) {
  auto projector = calib::read_projector(dir / "calibration.json");
  if (!projector) return make_error(projector.error().message + " (run touchshell calibrate first)");
  auto surface = read_mesh(dir / "surface.ply");
  if (!surface) return surface.error();
  auto context = render::GlContext::create_offscreen();
  if (!context) return context.error();
  auto renderer = render::ProjectorRenderer::create({projector->model, projector->projector_from_gfx3});
  if (!renderer) return renderer.error();
  return CalibratedRenderer{std::move(*projector), std::move(*surface), std::move(*context), std::move(*renderer)};
}

// The head content (a .glb, or the default head made here), fitted to the calibration's
// surface and uploaded to the renderer.
Result<render::FitReport> load_head(CalibratedRenderer& c, const std::string& content_file) {
  auto content = render::load_head_content(content_file);
  if (!content) return content.error();
  auto fitted = render::fit_to_surface(*content, c.surface, render::face_frame_from_projector(c.projector.projector_from_gfx3));
  if (!fitted) return fitted.error();
  if (auto s = c.renderer->set_content(fitted->content); !s) return s.error();
  return fitted->report;
}

nlohmann::json fit_json(const render::FitReport& r) {
  return {{"scale", r.scale},
          {"icp_rms_mm", r.icp_rms_mm},
          {"icp_pairs", r.icp_pairs},
          {"skin_vertices", r.skin_vertices},
          {"skin_on_scan", r.skin_on_scan},
          {"nose_tip_gfx3", {r.nose_tip_scan.x(), r.nose_tip_scan.y(), r.nose_tip_scan.z()}},
          {"landmarks_pinned", r.landmarks_pinned},
          {"landmark_rms_mm", r.landmark_rms_mm},
          {"landmarks_left_out", r.landmarks_left_out}};
}

// "name=value" pairs onto a pose.
Result<render::MorphWeights> pose_weights(const std::string& pose, const std::vector<std::string>& pairs) {
  auto weights = render::named_pose(pose);
  if (!weights) return make_error(fmt::format("--pose {}: not a pose; the poses are {}", pose, fmt::join(render::named_pose_names(), ", ")));
  for (const std::string& p : pairs) {
    const auto eq = p.find('=');
    char* end = nullptr;
    const float value = eq == std::string::npos ? 0 : std::strtof(p.c_str() + eq + 1, &end);
    if (eq == std::string::npos || eq == 0 || end == p.c_str() + eq + 1 || *end != '\0' || !std::isfinite(value)) {
      return make_error(fmt::format("--weight {}: expected name=number, e.g. jaw_open=0.5", p));
    }
    (*weights)[p.substr(0, eq)] = value;
  }
  return *weights;
}

int render_snapshot(const SnapshotOptions& o) {
  const std::filesystem::path dir(o.calibration), out(o.out);
  // The flags first, before any work.
  auto weights = pose_weights(o.pose, o.weights);
  if (!weights) return fail(weights.error().message);
  if (o.show != "face" && o.show != "surface" && o.show != "target" && o.show != "calibration-needed") {
    return fail(fmt::format("--show {}: expected face, surface, target or calibration-needed", o.show));
  }
  auto loaded = load_calibrated_renderer(dir);
  if (!loaded) return fail(loaded.error().message);
  auto& [projector, surface, context, renderer] = *loaded;
  const ImageSize size = projector.model.size();
  nlohmann::json report = {{"show", o.show}};
  if (o.show == "surface") {
    // The scanned surface, lit from the projector, with the accuracy test's target on the
    // middle of the image: how the scan itself lines up with the shell.
    for (const Status& s : {renderer->clear(), renderer->draw_mesh(surface, cv::Scalar(150, 190, 235)),
                            renderer->draw_target({size.width / 2.0, size.height / 2.0}, cv::Scalar(40, 40, 220))}) {
      if (!s) return fail(s.error().message);
    }
  } else {
    render::SceneState scene;
    if (o.show == "face") {
      auto fit = load_head(*loaded, o.content);
      if (!fit) return fail(fit.error().message);
      report["fit"] = fit_json(*fit);
      scene.weights = *weights;
    } else if (o.show == "target") {
      scene.screen = render::Screen::target;
      scene.target_pro2 = {size.width / 2.0, size.height / 2.0};
    } else {
      scene.screen = render::Screen::calibration_needed;
      scene.reason = "No calibration has been made for this shell yet.";
    }
    if (auto s = render::draw_scene(*renderer, scene); !s) return fail(s.error().message);
  }
  auto image = renderer->read_back();
  if (!image) return fail(image.error().message);
  std::error_code ec;
  std::filesystem::create_directories(out, ec);
  if (ec) return fail(fmt::format("{}: cannot create the folder: {}", out.string(), ec.message()));
  if (!cv::imwrite((out / "projector.png").string(), *image)) return fail(fmt::format("{}: cannot write", (out / "projector.png").string()));
  fmt::print("wrote {} ({}x{}, {} on {})\n", (out / "projector.png").string(), size.width, size.height, context->version(),
             context->renderer());
  if (report.contains("fit")) fmt::print("fit: {}\n", report["fit"].dump());
  if (o.board.empty()) return kExitOk;
  auto board = load_board(o.board);
  if (!board) return fail(board.error().message);
  if (!board->sim) return fail(fmt::format("{}: the camera views need a sim board", o.board));
  SteppedClock clock;
  auto rig = sim::Rig::create(*board, clock);
  if (!rig) return fail(rig.error().message);
  if (auto s = set_ir_mode((*rig)->gpio_lines(), false); !s) return fail(s.error().message);
  cv::Mat grey;
  cv::cvtColor(*image, grey, cv::COLOR_BGR2GRAY);  // the sim projector is monochrome
  if (auto s = (*rig)->projector().show(grey); !s) return fail(s.error().message);
  clock.advance(200'000'000);
  for (size_t c = 0; c < (*rig)->camera_count(); ++c) {
    const std::filesystem::path file = out / fmt::format("camera{}.png", c);
    if (!cv::imwrite(file.string(), (*rig)->render(c, clock.now(), 1))) return fail(fmt::format("{}: cannot write", file.string()));
    fmt::print("wrote {}\n", file.string());
  }
  return kExitOk;
}

struct BenchRenderOptions {
  std::string calibration, content;
  int frames = 60;
  double seconds = 5;
};

// The pose at frame k of the benchmark: the mouth, lids and gaze always moving, so that
// every frame streams new positions.
render::MorphWeights animated_pose(int k) {
  const float t = static_cast<float>(k) / 60.0f;
  return {{"jaw_open", 0.5f + 0.5f * std::sin(6.0f * t)},
          {"lip_upper_up", 0.5f + 0.5f * std::sin(4.0f * t)},
          {"eyelid_upper_L", 0.5f + 0.5f * std::sin(3.0f * t)},
          {"eyelid_upper_R", 0.5f + 0.5f * std::sin(3.0f * t)},
          {"gaze_left", 0.5f + 0.5f * std::sin(2.0f * t)},
          {"smile_L", 0.5f}, {"droop_R", 0.3f}};
}

// Frames of the fitted head at the projector's resolution, offscreen. First on this thread:
// clearing alone, then drawing the head (until glFinish) and reading it back, timed apart.
// Then the render loop on its own thread at the projector's refresh, fed a new pose at 60 Hz
// through Latest, presenting by read-back (as into the sim projector) and, separately, with
// no read-back (what a KMS flip costs in its place is a blit).
int bench_render(const BenchRenderOptions& o) {
  const std::filesystem::path dir(o.calibration);
  auto loaded = load_calibrated_renderer(dir);
  if (!loaded) return fail(loaded.error().message);
  auto& [projector, surface, context, renderer] = *loaded;
  const auto started = std::chrono::steady_clock::now();
  auto content = render::load_head_content(o.content);
  if (!content) return fail(content.error().message);
  auto fitted = render::fit_to_surface(*content, surface, render::face_frame_from_projector(projector.projector_from_gfx3));
  if (!fitted) return fail(fitted.error().message);
  const double fit_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - started).count();
  if (auto s = renderer->set_content(fitted->content); !s) return fail(s.error().message);
  size_t triangles = 0, vertices = 0;
  for (const auto& p : fitted->content.parts) triangles += p.triangles.size(), vertices += p.positions.size();
  using Clock = std::chrono::steady_clock;
  const auto ms = [](Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double, std::milli>(b - a).count(); };
  std::vector<double> clear_only, draw, readback, whole;
  for (int k = 0; k < o.frames; ++k) {
    const auto t0 = Clock::now();
    for (const Status& s : {renderer->clear(), render::gl_finish()}) {
      if (!s) return fail(s.error().message);
    }
    const auto t1 = Clock::now();
    render::SceneState scene;
    scene.weights = animated_pose(k);
    for (const Status& s : {render::draw_scene(*renderer, scene), render::gl_finish()}) {
      if (!s) return fail(s.error().message);
    }
    const auto t2 = Clock::now();
    auto image = renderer->read_back();
    if (!image) return fail(image.error().message);
    const auto t3 = Clock::now();
    clear_only.push_back(ms(t0, t1));
    draw.push_back(ms(t1, t2));
    readback.push_back(ms(t2, t3));
    whole.push_back(ms(t1, t3));
  }
  const std::string renderer_name = context->renderer();
  renderer.reset();  // this thread's context is done; the loops make their own
  context.reset();

  // The render thread, fed by this one.
  const auto threaded = [&](bool with_readback) -> Result<nlohmann::json> {
    Latest<render::SceneState> latest;
    SteadyClock steady;
    render::PresentStep present = with_readback ? render::present_by_readback([](const cv::Mat&) { return Status{}; })
                                                : render::PresentStep([](render::ProjectorRenderer&, const render::FrameInfo&) { return render::gl_finish(); });
    render::RenderLoop loop(60.0, render::scene_draw_step(latest), std::move(present),
                            render::PacingClock{[&steady] { return steady.now(); }, [&steady](Nanoseconds t) { steady.sleep_until(t); }});
    render::SceneState first;
    first.weights = animated_pose(0);
    latest.set(first);
    const render::HeadContent& head = fitted->content;
    if (auto s = loop.start({projector.model, projector.projector_from_gfx3}, [&head](render::ProjectorRenderer& r) { return r.set_content(head); }); !s) {
      return s.error();
    }
    const auto begin = Clock::now();
    int k = 0;
    while (ms(begin, Clock::now()) < o.seconds * 1000) {
      std::this_thread::sleep_for(std::chrono::microseconds(16667));
      render::SceneState next;
      next.weights = animated_pose(++k);
      latest.set(next);
    }
    const render::RenderCounters counters = loop.counters();
    const double elapsed = ms(begin, Clock::now()) / 1000;
    loop.stop();
    if (!loop.last_error().empty()) return make_error(loop.last_error());
    return nlohmann::json{{"fps", static_cast<double>(counters.frames) / elapsed},
                          {"frames", counters.frames},
                          {"late", counters.late},
                          {"poses_published", k},
                          {"seconds", elapsed}};
  };
  auto with_readback = threaded(true);
  if (!with_readback) return fail(with_readback.error().message);
  auto without_readback = threaded(false);
  if (!without_readback) return fail(without_readback.error().message);

  const ImageSize size = projector.model.size();
  const nlohmann::json out = {{"renderer", renderer_name},
                              {"resolution", fmt::format("{}x{}", size.width, size.height)},
                              {"content", o.content.empty() ? "the default head, fitted to the calibration's surface" : o.content},
                              {"vertices", vertices},
                              {"triangles", triangles},
                              {"fit_ms", fit_ms},
                              {"this_thread",
                               {{"clear_ms", {{"median", median_of(clear_only)}}},
                                {"draw_head_ms", {{"median", median_of(draw)}}},
                                {"readback_ms", {{"median", median_of(readback)}}},
                                {"frame_ms", {{"median", median_of(whole)}}},
                                {"fps", 1000.0 / median_of(whole)},
                                {"frames", o.frames}}},
                              {"render_thread_60hz_readback", *with_readback},
                              {"render_thread_60hz_no_readback", *without_readback}};
  fmt::print("{}\n", out.dump(2));
  return kExitOk;
}

struct EvalRenderOptions {
  std::string board, calibration;
};

// Dots at the calibrated table's surface points through the calibrated projector, seen by
// the sim cameras, against where the calibrated table says they appear.
int eval_render(const EvalRenderOptions& o) {
  auto board = load_board(o.board);
  if (!board) return fail(board.error().message);
  if (!board->sim) return fail(fmt::format("{}: eval render needs a sim board", o.board));
  const std::filesystem::path dir(o.calibration);
  auto projector = calib::read_projector(dir / "calibration.json");
  if (!projector) return fail(projector.error().message + " (run touchshell calibrate first)");
  auto lut = LookupTable::load(dir / "lut.bin", {board->name, static_cast<int>(board->cameras.size())});
  if (!lut) return fail(lut.error().message);
  auto context = render::GlContext::create_offscreen();
  if (!context) return fail(context.error().message);
  SteppedClock clock;
  auto rig = sim::Rig::create(*board, clock);
  if (!rig) return fail(rig.error().message);
  auto errors = eval::render_dot_errors(**rig, *lut, {projector->model, projector->projector_from_gfx3});
  if (!errors) return fail(errors.error().message);
  std::vector<double> px = errors->px;
  std::sort(px.begin(), px.end());
  nlohmann::json out = {{"dots", errors->dots}, {"seen", px.size()}};
  if (!px.empty()) {
    out["median_px"] = px[px.size() / 2];
    out["p95_px"] = px[std::min(px.size() - 1, px.size() * 95 / 100)];
    out["max_px"] = px.back();
  }
  out["measures"] = "camera pixels between a dot drawn at a table point through the projector and where the table says the point appears";
  fmt::print("{}\n", out.dump(2));
  return px.empty() ? kExitFailure : kExitOk;
}

struct ContentOptions {
  std::string out, calibration, content, board;
  bool nose_only = false;
};

// With a sim board: how far each landmark of the fitted face lies from the shell's own.
Result<nlohmann::json> fitted_landmark_errors(const std::string& board_path, const render::HeadContent& fitted) {
  auto board = load_board(board_path);
  if (!board) return board.error();
  if (!board->sim) return make_error(fmt::format("{}: --board needs a sim board (its true shell)", board_path));
  auto gfx3_from_rig = true_gfx3_from_rig(*board);
  if (!gfx3_from_rig) return gfx3_from_rig.error();
  return landmarks_against_the_shell(*board, *gfx3_from_rig, [&](const std::string& name) -> std::optional<Eigen::Vector3d> {
    if (name == "nose_tip") return fitted.landmarks.nose_tip.cast<double>();
    const auto it = fitted.landmarks.face.find(name);
    if (it == fitted.landmarks.face.end()) return std::nullopt;  // the content does not have it
    return it->second.cast<double>();
  });
}

int content_generate(const ContentOptions& o) {
  const render::HeadContent head = render::generate_default_head();
  if (auto s = render::write_head_glb(head, o.out); !s) return fail(s.error().message);
  size_t vertices = 0, triangles = 0;
  for (const auto& p : head.parts) vertices += p.positions.size(), triangles += p.triangles.size();
  fmt::print("wrote {}: {} parts, {} vertices, {} triangles, morph targets: {}\n", o.out, head.parts.size(), vertices, triangles,
             fmt::join(render::morph_names(head), " "));
  return kExitOk;
}

// The content fitted to the calibration's surface, written as .glb in GFX3 (for a look in
// Blender), with the fit's figures.
int content_fit(const ContentOptions& o) {
  auto content = render::load_head_content(o.content);
  if (!content) return fail(content.error().message);
  const std::filesystem::path dir(o.calibration);
  auto projector = calib::read_projector(dir / "calibration.json");
  if (!projector) return fail(projector.error().message + " (run touchshell calibrate first)");
  auto surface = read_mesh(dir / "surface.ply");
  if (!surface) return fail(surface.error().message);
  render::FitOptions options;
  options.pin_landmarks = !o.nose_only;
  auto fitted = render::fit_to_surface(*content, *surface, render::face_frame_from_projector(projector->projector_from_gfx3), options);
  if (!fitted) return fail(fitted.error().message);
  if (auto s = render::write_head_glb(fitted->content, o.out); !s) return fail(s.error().message);
  nlohmann::json out = {{"out", o.out}, {"fit", fit_json(fitted->report)}};
  if (!o.board.empty()) {
    auto errors = fitted_landmark_errors(o.board, fitted->content);
    if (!errors) return fail(errors.error().message);
    out["landmarks_against_the_shell"] = *errors;
  }
  fmt::print("{}\n", out.dump(2));
  return kExitOk;
}

}  // namespace

void add_render_commands(CLI::App& app, int& result) {
  CLI::App* content = app.add_subcommand("content", "The patient head's content (glTF 2.0)");
  content->require_subcommand(1);
  auto c = std::make_shared<ContentOptions>();
  CLI::App* generate = content->add_subcommand("generate", "Write the default head (meshes, morph targets, textures) as .glb");
  generate->add_option("--out", c->out, "the .glb to write")->required();
  generate->callback([c, &result] { result = content_generate(*c); });
  CLI::App* fit = content->add_subcommand("fit", "Fit head content to a calibration's scanned surface; writes the fitted .glb (GFX3) and prints the fit");
  fit->add_option("--calibration", c->calibration, "the calibration folder (calibration.json, surface.ply)")->required();
  fit->add_option("--content", c->content, "the head as .glb (default: the generated default head)");
  fit->add_option("--out", c->out, "the fitted .glb to write")->required();
  fit->add_option("--board", c->board, "a sim board: also how far the fitted face's landmarks lie from the shell's true ones");
  fit->add_flag("--nose-only", c->nose_only, "place the face by its nose tip alone, as before landmarks (for comparison)");
  fit->callback([c, &result] { result = content_fit(*c); });

  CLI::App* render = app.add_subcommand("render", "Drawing through the virtual projector");
  render->require_subcommand(1);
  auto o = std::make_shared<SnapshotOptions>();
  CLI::App* snapshot = render->add_subcommand(
      "snapshot", "The head fitted to the calibration, drawn through its projector (projector.png), and, with a sim board, "
                  "what each camera sees of it on the shell (camera<i>.png)");
  snapshot->add_option("--calibration", o->calibration, "the calibration folder (calibration.json, surface.ply)")->required();
  snapshot->add_option("--show", o->show, "face, surface (the scan, lit), target or calibration-needed")->capture_default_str();
  snapshot->add_option("--content", o->content, "the head as .glb (default: the generated default head)");
  snapshot->add_option("--pose", o->pose, fmt::format("the face's pose: {}", fmt::join(render::named_pose_names(), ", ")))->capture_default_str();
  snapshot->add_option("--weight", o->weights, "a morph target's weight on top of the pose, name=value (repeatable)");
  snapshot->add_option("--board", o->board, "a sim board: also render the cameras' views");
  snapshot->add_option("--out", o->out, "the folder for the pictures")->required();
  snapshot->callback([o, &result] { result = render_snapshot(*o); });

  auto e = std::make_shared<EvalRenderOptions>();
  CLI::App* er = app.get_subcommand("eval")->add_subcommand(  // made by add_calibrate_commands
      "render", "Dots drawn through the calibrated virtual projector, seen by the sim cameras, against where the lookup table "
                "says they appear (JSON)");
  er->add_option("--board", e->board, "the sim board the calibration was made on")->required();
  er->add_option("--calibration", e->calibration, "the calibration folder (calibration.json, lut.bin)")->required();
  er->callback([e, &result] { result = eval_render(*e); });

  CLI::App* bench = app.get_subcommand("bench");  // made by add_sense_commands
  auto b = std::make_shared<BenchRenderOptions>();
  CLI::App* br = bench->add_subcommand("render", "The head offscreen at the projector's resolution: draw and read-back times, and the render thread's frame rate, JSON");
  br->add_option("--calibration", b->calibration, "the calibration folder (calibration.json, surface.ply)")->required();
  br->add_option("--content", b->content, "the head as .glb (default: the generated default head)");
  br->add_option("--seconds", b->seconds, "seconds for each render-thread run")->capture_default_str()->check(CLI::Range(0.5, 600.0));
  br->add_option("--frames", b->frames, "frames timed")->capture_default_str()->check(CLI::Range(3, 100000));
  br->callback([b, &result] { result = bench_render(*b); });
}

}  // namespace touchshell::cli
