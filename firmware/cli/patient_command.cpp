// touchshell patient say|regions|demo: the patient's voice to WAV, the face's regions baked
// into a calibration's lookup table, and a picture sequence of a touch and its answer and of
// a mode switch on the sim rig (patient exam: patient_exam_command.cpp).
#include <fmt/format.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "calibrated_patient.h"
#include "commands.h"
#include "touchshell/core/board.h"
#include "touchshell/devices/ir_mode.h"
#include "touchshell/patient/patient.h"
#include "touchshell/render/gl_context.h"
#include "touchshell/render/head_generator.h"
#include "touchshell/render/scene.h"
#include "touchshell/sense/engine.h"
#include "touchshell/sim/rig.h"

namespace touchshell::cli {
namespace {

int fail(const std::string& message) {
  fmt::print(stderr, "{}\n", message);
  return kExitFailure;
}

struct SayOptions {
  std::string line, text, out;
  int dysarthria = 0;
};

int patient_say(const SayOptions& o) {
  std::string text = o.text, name = "text";
  if (!o.line.empty()) {
    const auto lines = patient::default_lines();
    const auto l = lines.named.find(o.line);
    if (l == lines.named.end()) {
      std::vector<std::string> ids;
      for (const auto& [id, line] : lines.named) ids.push_back(id);
      return fail(fmt::format("--line {}: not a line; the lines are {}", o.line, fmt::join(ids, ", ")));
    }
    text = l->second;
    name = o.line;
  }
  if (text.empty()) return fail("give --line or --text");
  auto speech = patient::Speech::create();
  if (!speech) return fail(speech.error().message);
  auto u = (*speech)->synthesize(text, patient::speech_style(o.dysarthria));
  if (!u) return fail(u.error().message);
  patient::WavSink sink(o.out);
  if (auto s = sink.play(*u, name); !s) return fail(s.error().message);
  fmt::print("{}\n", nlohmann::json{{"file", sink.last_file().string()},
                                    {"text", text},
                                    {"dysarthria", o.dysarthria},
                                    {"seconds", u->seconds()},
                                    {"phonemes", u->phonemes.size()},
                                    {"rms", patient::rms(*u, 0, u->seconds())}}
                         .dump(2));
  return kExitOk;
}

// A colour per region for pictures.
cv::Vec3b region_colour(patient::Region r) {
  static const cv::Vec3b colours[] = {{0, 0, 0},      {180, 120, 60}, {60, 160, 200}, {200, 80, 200}, {140, 60, 140}, {80, 200, 120},
                                      {40, 140, 80},  {60, 60, 220},  {80, 200, 240}, {30, 120, 240}, {200, 200, 200}, {150, 150, 150}};
  return colours[static_cast<size_t>(r) % std::size(colours)];
}

struct RegionsOptions {
  std::string board, calibration, content;
};

// Bakes the regions into the calibration's lut.bin (replaced atomically) and draws them in
// projector space (regions.png).
int patient_regions(const RegionsOptions& o) {
  auto board = load_board(o.board);
  if (!board) return fail(board.error().message);
  const std::filesystem::path dir(o.calibration);
  auto loaded = load_calibrated_patient(*board, dir, o.content);
  if (!loaded) return fail(loaded.error().message);
  if (auto s = loaded->lut->write(dir / "lut.bin"); !s) return fail(s.error().message);
  const ImageSize p = loaded->lut->projector_size();
  cv::Mat picture(p.height, p.width, CV_8UC3, cv::Scalar(0, 0, 0));
  for (int y = 0; y < p.height; ++y) {
    for (int x = 0; x < p.width; ++x) {
      if (const auto s = loaded->lut->projector(x, y)) picture.at<cv::Vec3b>(y, x) = region_colour(static_cast<patient::Region>(s->region));
    }
  }
  if (!cv::imwrite((dir / "regions.png").string(), picture)) return fail(fmt::format("{}: cannot write", (dir / "regions.png").string()));
  const patient::RegionCounts counts = patient::count_regions(*loaded->lut);
  nlohmann::json j = nlohmann::json::object();
  for (int r = 0; r < patient::kRegionCount; ++r) j[patient::region_id(static_cast<patient::Region>(r))] = counts.projector_pixels[static_cast<size_t>(r)];
  fmt::print("{}\n", nlohmann::json{{"lut", (dir / "lut.bin").string()}, {"picture", (dir / "regions.png").string()}, {"projector_pixels", j}}.dump(2));
  return kExitOk;
}

struct DemoOptions {
  std::string board, calibration, content, out;
};

constexpr Nanoseconds kMs = 1'000'000, kFrame = 16'666'667;


void caption(cv::Mat& image, const std::string& text, double scale) {
  const int thickness = std::max(1, static_cast<int>(2 * scale));
  const cv::Size t = cv::getTextSize(text, cv::FONT_HERSHEY_SIMPLEX, scale, thickness, nullptr);
  const cv::Point at((image.cols - t.width) / 2, image.rows - static_cast<int>(24 * scale));
  cv::rectangle(image, cv::Rect(at.x - 12, at.y - t.height - 12, t.width + 24, t.height + 24), cv::Scalar(30, 30, 30), cv::FILLED);
  cv::putText(image, text, at, cv::FONT_HERSHEY_SIMPLEX, scale, cv::Scalar(255, 255, 255), thickness, cv::LINE_AA);
}

// On a sim board: a finger touches the patient's left cheek; sensing finds it, the table
// gives its region, the patient answers (its voice as WAV). Then the instructor switches to
// a left facial palsy of 2 and the face blends over half a second. Pictures of each step.
int patient_demo(const DemoOptions& o) {
  auto board = load_board(o.board);
  if (!board) return fail(board.error().message);
  if (!board->sim) return fail(fmt::format("{}: the demo needs a sim board", o.board));
  auto loaded = load_calibrated_patient(*board, o.calibration, o.content);
  if (!loaded) return fail(loaded.error().message);
  const std::filesystem::path out(o.out);
  std::error_code ec;
  std::filesystem::create_directories(out, ec);
  if (ec) return fail(fmt::format("{}: cannot create the folder: {}", out.string(), ec.message()));
  auto touches = SimTouches::create(*board, loaded->lut);
  if (!touches) return fail(touches.error().message);
  SteppedClock& clock = (*touches)->clock();
  sim::Rig* rig = &(*touches)->rig();
  auto context = render::GlContext::create_offscreen();
  if (!context) return fail(context.error().message);
  auto renderer = render::ProjectorRenderer::create({loaded->projector.model, loaded->projector.projector_from_gfx3});
  if (!renderer) return fail(renderer.error().message);
  if (auto s = (*renderer)->set_content(loaded->fitted.content); !s) return fail(s.error().message);
  auto speech = patient::Speech::create();
  if (!speech) return fail(speech.error().message);
  patient::WavSink audio(out / "audio");
  EventBus<patient::PatientEvent> bus;
  std::vector<patient::PatientEvent> events;
  bus.subscribe([&](const patient::PatientEvent& e) { events.push_back(e); });
  patient::Patient patient({}, loaded->fitted.content, speech->get(), &audio, &bus);

  // A finger well inside the left cheek, felt through the table.
  const auto target = deepest_pixel(*loaded, patient::Region::cheek_left);
  if (!target) return fail("the table has no left cheek to touch");
  cv::Mat ir;
  auto downs = (*touches)->fingers_down({{*target, 0.0}}, 5, &ir);
  if (!downs) return fail(downs.error().message);
  if (downs->empty()) return fail("sensing did not feel the finger");
  const std::optional<sense::TouchEvent> down = downs->front();
  patient.touch({down->id, patient::TouchPhase::down, 0, down->gfx3, static_cast<patient::Region>(down->region)});
  patient.tick(static_cast<Nanoseconds>(patient::PatientOptions{}.stimulus_s * 1e9));  // the stimulus closes and is answered
  std::string answer;
  for (const auto& e : events) {
    if (e.kind == patient::PatientEvent::Kind::response_started) answer = e.text;
  }
  cv::Mat ir_bgr;
  cv::cvtColor(ir, ir_bgr, cv::COLOR_GRAY2BGR);
  caption(ir_bgr, fmt::format("IR camera 0: touch {} on the {}", down->id, patient::region_name(static_cast<patient::Region>(down->region))), 0.5);
  if (!cv::imwrite((out / "touch_1_ir.png").string(), ir_bgr)) return fail(fmt::format("{}: cannot write", (out / "touch_1_ir.png").string()));

  // The face answering, with the touch mask, through the projector and as a camera sees it.
  render::SceneState scene;
  scene.weights = patient.weights(300 * kMs);
  scene.touches = {{down->gfx3, 16, 0.3}};
  scene.touch_mask = true;
  if (auto st = render::draw_scene(**renderer, scene); !st) return fail(st.error().message);
  auto projected = (*renderer)->read_back();
  if (!projected) return fail(projected.error().message);
  if (auto st = set_ir_mode(rig->gpio_lines(), false); !st) return fail(st.error().message);
  cv::Mat grey;
  cv::cvtColor(*projected, grey, cv::COLOR_BGR2GRAY);
  if (auto st = rig->projector().show(grey); !st) return fail(st.error().message);
  clock.sleep_until(clock.now() + 300 * kMs);
  cv::Mat seen;
  cv::cvtColor(rig->render(0, clock.now(), (*touches)->next_sequence()), seen, cv::COLOR_GRAY2BGR);
  caption(seen, fmt::format("\"{}\"", answer), 0.55);
  if (!cv::imwrite((out / "touch_2_answer.png").string(), seen)) return fail(fmt::format("{}: cannot write", (out / "touch_2_answer.png").string()));

  // The mode switch: normal to a left facial palsy of 2, blended over half a second.
  patient::Findings f;
  f.mode = patient::Mode::neurological;
  f.affected = patient::Side::left;
  f.facial_palsy = 2;
  const Nanoseconds switch_at = 10'000 * kMs;
  if (auto st = patient.set_findings(f, switch_at); !st) return fail(st.error().message);
  std::vector<cv::Mat> strip;
  for (int k = 0; k <= 5; ++k) {
    render::SceneState frame;
    frame.weights = patient.weights(switch_at + k * 120 * kMs);
    if (auto st = render::draw_scene(**renderer, frame); !st) return fail(st.error().message);
    auto image = (*renderer)->read_back();
    if (!image) return fail(image.error().message);
    // The face's part of the picture, at half size.
    const ImageSize p = loaded->lut->projector_size();
    const cv::Rect face(p.width / 4, 0, p.width / 2, p.height);
    cv::Mat small;
    cv::resize((*image)(face & cv::Rect(0, 0, image->cols, image->rows)), small, cv::Size(), 0.4, 0.4, cv::INTER_AREA);
    caption(small, fmt::format("{} ms", k * 120), 0.6);
    if (!cv::imwrite((out / fmt::format("mode_switch_{}.png", k)).string(), small)) return fail(fmt::format("{}: cannot write", out.string()));
    strip.push_back(small);
  }
  cv::Mat sheet;
  cv::hconcat(strip, sheet);
  if (!cv::imwrite((out / "mode_switch.png").string(), sheet)) return fail(fmt::format("{}: cannot write", (out / "mode_switch.png").string()));
  fmt::print("{}\n", nlohmann::json{{"touched_region", patient::region_id(static_cast<patient::Region>(down->region))},
                                    {"answer", answer},
                                    {"audio", audio.last_file().string()},
                                    {"pictures", {"touch_1_ir.png", "touch_2_answer.png", "mode_switch.png"}}}
                         .dump(2));
  return kExitOk;
}

}  // namespace

void add_patient_commands(CLI::App& app, int& result) {
  CLI::App* patient = app.add_subcommand("patient", "The patient: voice, regions, a demonstration and the exam by touch on the sim rig");
  patient->require_subcommand(1);
  auto say = std::make_shared<SayOptions>();
  CLI::App* s = patient->add_subcommand("say", "Synthesise one of the patient's lines (or any text) to WAV, JSON out");
  s->add_option("--line", say->line, "a named line: greeting, pain, confusion, month, age, name");
  s->add_option("--text", say->text, "or any text");
  s->add_option("--dysarthria", say->dysarthria, "NIHSS dysarthria 0-2")->check(CLI::Range(0, 2))->capture_default_str();
  s->add_option("--out", say->out, "the folder for the WAV")->required();
  s->callback([say, &result] { result = patient_say(*say); });
  auto regions = std::make_shared<RegionsOptions>();
  CLI::App* r = patient->add_subcommand("regions", "Bake the face's regions into a calibration's lookup table and draw them (regions.png)");
  r->add_option("--board", regions->board, "the board the calibration was made on")->required();
  r->add_option("--calibration", regions->calibration, "the calibration folder")->required();
  r->add_option("--content", regions->content, "the head as .glb (default: the generated default head)");
  r->callback([regions, &result] { result = patient_regions(*regions); });
  auto demo = std::make_shared<DemoOptions>();
  CLI::App* d = patient->add_subcommand("demo", "On a sim board: a touch on the left cheek and its answer, then a switch to a left palsy; pictures");
  d->add_option("--board", demo->board, "a sim board")->required();
  d->add_option("--calibration", demo->calibration, "its calibration folder")->required();
  d->add_option("--content", demo->content, "the head as .glb (default: the generated default head)");
  d->add_option("--out", demo->out, "the folder for the pictures and the audio")->required();
  d->callback([demo, &result] { result = patient_demo(*demo); });
  add_patient_exam_command(*patient, result);
}

}  // namespace touchshell::cli
