// touchshell patient exam: the stroke exam by touch through the whole chain on a sim board
// and a calibration's own table: sim IR frames -> sensing -> the region from the table ->
// the patient with the findings given. It touches the left and the right of the forehead,
// the upper lip and the chin, each cheek, then both cheeks 0.15 s apart (double
// stimulation), and prints what the patient made of each touch as JSON.
#include <fmt/format.h>

#include <nlohmann/json.hpp>
#include <set>

#include "calibrated_patient.h"
#include "commands.h"
#include "touchshell/patient/patient.h"

namespace touchshell::cli {
namespace {

struct ExamOptions {
  std::string board, calibration, content, findings = "{}";
};

struct ExamSpot {
  const char* name;
  patient::Region region;
  int side;  // +1 the patient's left, -1 the right
};
constexpr ExamSpot kSpots[] = {{"forehead, left", patient::Region::forehead, 1},   {"forehead, right", patient::Region::forehead, -1},
                               {"upper lip, left", patient::Region::lip_upper, 1}, {"upper lip, right", patient::Region::lip_upper, -1},
                               {"chin, left", patient::Region::chin, 1},           {"chin, right", patient::Region::chin, -1},
                               {"left cheek", patient::Region::cheek_left, 1},     {"right cheek", patient::Region::cheek_right, -1}};

const char* side_name(int side) { return side > 0 ? "left" : side < 0 ? "right" : "midline"; }

int patient_exam(const ExamOptions& o) {
  auto board = load_board(o.board);
  if (print_if_failed(board)) return kExitFailure;
  if (!board->sim) {
    fmt::print(stderr, "{}: the exam puts a simulated finger down, so it needs a sim board\n", o.board);
    return kExitFailure;
  }
  const nlohmann::json asked = nlohmann::json::parse(o.findings, nullptr, false);
  if (asked.is_discarded()) {
    fmt::print(stderr, "--findings: not JSON: {}\n", o.findings);
    return kExitUsage;
  }
  patient::Findings start;
  start.mode = patient::Mode::neurological;  // the exam is of a stroke patient unless told otherwise
  auto findings = patient::findings_from_json(asked, start);
  if (!findings) {
    fmt::print(stderr, "--findings: {}\n", findings.error().message);
    return kExitUsage;
  }
  auto loaded = load_calibrated_patient(*board, o.calibration, o.content);
  if (print_if_failed(loaded)) return kExitFailure;
  auto touches = SimTouches::create(*board, loaded->lut);
  if (print_if_failed(touches)) return kExitFailure;
  EventBus<patient::PatientEvent> bus;
  std::vector<patient::PatientEvent> events;
  bus.subscribe([&](const patient::PatientEvent& e) { events.push_back(e); });
  patient::PatientOptions options;
  options.idle_life = false;
  patient::Patient patient(options, loaded->fitted.content, nullptr, nullptr, &bus);
  if (print_if_failed(patient.set_findings(*findings, 0))) return kExitFailure;

  // Puts the fingers down, gives their downs to the patient as one go (far from the last, so
  // that nothing is held back as a repeat) and returns what it made of them.
  Nanoseconds base = 0;
  uint64_t seed = 71;
  const auto examine = [&](const std::string& name, const std::vector<std::pair<Eigen::Vector2d, double>>& fingers) -> Result<nlohmann::json> {
    auto downs = (*touches)->fingers_down(fingers, seed++);
    if (!downs) return downs.error();
    base += 10'000'000'000;
    events.clear();
    for (const auto& e : *downs) patient.touch({e.id, patient::TouchPhase::down, base + e.timestamp, e.gfx3, static_cast<patient::Region>(e.region)});
    patient.tick(base + 3'000'000'000);
    nlohmann::json felt = nlohmann::json::array();
    std::string said;
    std::set<int> stimuli;
    for (const auto& e : events) {
      if (e.kind == patient::PatientEvent::Kind::response_started) said = e.text;
      if (e.kind != patient::PatientEvent::Kind::touched) continue;
      stimuli.insert(e.stimulus);
      felt.push_back({{"region", patient::region_id(e.region)}, {"side", side_name(e.side)}, {"reason", e.reason}, {"stimulus", e.stimulus}});
    }
    return nlohmann::json{{"spot", name}, {"fingers", fingers.size()}, {"sensed", downs->size()}, {"touches", felt}, {"stimuli", stimuli.size()}, {"said", said}};
  };
  nlohmann::json single = nlohmann::json::array();
  for (const ExamSpot& spot : kSpots) {
    const auto pro2 = deepest_pixel(*loaded, spot.region, spot.side);
    if (!pro2) {
      fmt::print(stderr, "the table has no {} to touch\n", spot.name);
      return kExitFailure;
    }
    auto r = examine(spot.name, {{*pro2, 0.0}});
    if (print_if_failed(r)) return kExitFailure;
    single.push_back(*r);
  }
  const auto left = deepest_pixel(*loaded, patient::Region::cheek_left, 1), right = deepest_pixel(*loaded, patient::Region::cheek_right, -1);
  auto both = examine("both cheeks, 0.15 s apart", {{*left, 0.0}, {*right, 0.15}});
  if (print_if_failed(both)) return kExitFailure;
  fmt::print("{}\n", nlohmann::json{{"calibration", o.calibration}, {"findings", patient::to_json(*findings)}, {"single", single}, {"double_stimulation", *both}}.dump(2));
  return kExitOk;
}

}  // namespace

void add_patient_exam_command(CLI::App& patient, int& result) {
  auto exam = std::make_shared<ExamOptions>();
  CLI::App* e = patient.add_subcommand("exam", "On a sim board: the exam by touch through sensing on a calibration's table, with the findings given; JSON out");
  e->add_option("--board", exam->board, "a sim board")->required();
  e->add_option("--calibration", exam->calibration, "its calibration folder")->required();
  e->add_option("--content", exam->content, "the head as .glb (default: the generated default head)");
  e->add_option("--findings", exam->findings, "the findings as JSON, as PUT /api/findings takes them (neurological unless \"mode\" says)")->capture_default_str();
  e->callback([exam, &result] { result = patient_exam(*exam); });
}

}  // namespace touchshell::cli
