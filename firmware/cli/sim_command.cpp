// touchshell sim snapshot: what the simulated cameras see, with the ground truth beside it.
#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "commands.h"
#include "touchshell/calib/camera_files.h"
#include "touchshell/core/atomic_file.h"
#include "touchshell/core/board.h"
#include "touchshell/devices/ir_mode.h"
#include "touchshell/sim/rig.h"

namespace touchshell::cli {
namespace {

struct SnapshotOptions {
  std::string board;
  std::string mode = "ir";
  std::string pattern;
  std::string scenario;
  int frame = -1;
  int view = 0;
  int sheet_width = 0;
  std::string out;
};

// A grid of white circles on black, the kind of image calibration projects.
cv::Mat circle_grid(ImageSize size) {
  cv::Mat image(size.height, size.width, CV_8UC1, cv::Scalar(0));
  const int pitch = 40, radius = 9;
  for (int y = pitch / 2; y < size.height; y += pitch) {
    for (int x = pitch / 2; x < size.width; x += pitch) {
      cv::circle(image, {x, y}, radius, cv::Scalar(255), cv::FILLED, cv::LINE_AA);
    }
  }
  return image;
}

nlohmann::json to_json(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }
// The same JSON for cameras and poses as cameras.json.
using calib::to_json;

int snapshot(const SnapshotOptions& o) {
  auto board = load_board(o.board);
  if (print_if_failed(board)) return kExitFailure;
  SteppedClock clock;
  auto rig = sim::Rig::create(*board, clock);
  if (print_if_failed(rig)) return kExitFailure;
  sim::Rig& r = **rig;
  if (auto status = set_ir_mode(r.gpio_lines(), o.mode == "ir"); print_if_failed(status)) return kExitFailure;

  cv::Mat pattern;
  if (o.mode == "visible") {
    const ImageSize size = r.projector().size();
    if (o.pattern.empty()) {
      pattern = circle_grid(size);
    } else {
      pattern = cv::imread(o.pattern, cv::IMREAD_GRAYSCALE);
      if (pattern.empty()) {
        fmt::print(stderr, "{}: cannot read the pattern image\n", o.pattern);
        return kExitFailure;
      }
      if (pattern.cols != size.width || pattern.rows != size.height) {
        cv::resize(pattern, pattern, cv::Size(size.width, size.height), 0, 0, cv::INTER_AREA);
      }
    }
    if (auto status = r.projector().show(pattern); print_if_failed(status)) return kExitFailure;
  }
  if (o.mode == "jig") {
    if (auto status = r.show_jig(o.view); print_if_failed(status)) return kExitFailure;
  }
  if (!o.scenario.empty()) {
    auto scenario = sim::load_scenario(o.scenario);
    if (print_if_failed(scenario)) return kExitFailure;
    if (auto status = r.set_scenario(*scenario, 0); !status) {
      fmt::print(stderr, "{}: {}\n", o.scenario, status.error().message);
      return kExitFailure;
    }
  }
  // By default, the first camera frame after the pattern's light has reached the shell (the
  // latency counts projector frames).
  const double latency_s = board->sim->projector.latency_frames / board->projectors[0].refresh_hz;
  const int frame = o.frame >= 0 ? o.frame : static_cast<int>(std::ceil(latency_s * board->cameras[0].fps)) + 1;
  const Nanoseconds t = static_cast<Nanoseconds>(frame) * period_of(board->cameras[0].fps);
  clock.sleep_until(t);

  std::error_code ec;
  std::filesystem::create_directories(o.out, ec);
  if (ec) {
    fmt::print(stderr, "{}: cannot create the folder: {}\n", o.out, ec.message());
    return kExitFailure;
  }
  const sim::Truth& truth = r.truth();
  std::vector<cv::Mat> tiles;
  nlohmann::json doc = {{"board", board->name}, {"mode", o.mode}, {"frame", frame},
                        {"time_s", static_cast<double>(t) / 1e9},
                        {"gfx3", "camera 0's frame; rig: the shell's frame (mm, +y up, face toward +z)"}};
  for (size_t i = 0; i < r.camera_count(); ++i) {
    const cv::Mat image = r.render(i, t, static_cast<uint64_t>(frame));
    const std::string file = fmt::format("{}.png", r.camera(i).name());
    if (!cv::imwrite((std::filesystem::path(o.out) / file).string(), image)) {
      fmt::print(stderr, "{}: cannot write\n", (std::filesystem::path(o.out) / file).string());
      return kExitFailure;
    }
    cv::Mat tile = image.clone();
    cv::putText(tile, r.camera(i).name(), {8, 24}, cv::FONT_HERSHEY_SIMPLEX, 0.7, cv::Scalar(255), 2);
    tiles.push_back(tile);
    const auto& c = truth.cameras()[i];
    doc["cameras"].push_back({{"name", c.name}, {"image", file}, {"model", to_json(c.model)},
                              {"camera_from_rig", to_json(c.camera_from_rig)},
                              {"camera_from_gfx3", to_json(c.camera_from_rig * truth.gfx3_from_rig().inverse())}});
  }
  // All cameras in one picture, two to a row, for people to look at.
  if (!tiles.empty()) {
    const cv::Mat blank(tiles[0].size(), tiles[0].type(), cv::Scalar::all(0));
    std::vector<cv::Mat> rows;
    for (size_t i = 0; i < tiles.size(); i += 2) {
      cv::Mat row;
      const cv::Mat& right = i + 1 < tiles.size() && tiles[i + 1].size() == tiles[i].size() ? tiles[i + 1] : blank;
      cv::hconcat(tiles[i], right, row);
      rows.push_back(row);
    }
    cv::Mat sheet;
    cv::vconcat(rows, sheet);
    if (o.sheet_width > 0 && o.sheet_width < sheet.cols) {
      cv::resize(sheet, sheet, cv::Size(o.sheet_width, sheet.rows * o.sheet_width / sheet.cols), 0, 0, cv::INTER_AREA);
    }
    cv::imwrite((std::filesystem::path(o.out) / "cameras.png").string(), sheet);
  }
  doc["projector"] = {{"model", to_json(truth.projector().model)},
                      {"projector_from_rig", to_json(truth.projector().projector_from_rig)},
                      {"projector_from_gfx3", to_json(truth.projector().projector_from_rig * truth.gfx3_from_rig().inverse())}};
  doc["actors"] = nlohmann::json::array();
  for (const auto& a : truth.actors_at(t)) {
    nlohmann::json j = {{"name", a.name}, {"kind", a.kind == sim::ActorKind::palm ? "palm" : "finger"},
                        {"glove", a.glove}, {"height_mm", a.height_mm},
                        {"contact_rig_mm", to_json(a.contact_rig)}, {"contact_gfx3_mm", to_json(a.contact_gfx3)},
                        {"normal_rig", to_json(a.normal_rig)}};
    j["pro2"] = a.pro2 ? nlohmann::json{a.pro2->x(), a.pro2->y()} : nlohmann::json(nullptr);
    doc["actors"].push_back(j);
  }
  if (o.mode == "jig") {
    doc["jig"] = {{"view", o.view}, {"squares", {truth.jig().squares_x, truth.jig().squares_y}},
                  {"square_mm", truth.jig().square_mm},
                  {"rig_from_board", to_json(truth.jig().rig_from_board[static_cast<size_t>(o.view)])}};
  }
  if (auto status = write_file_atomically(std::filesystem::path(o.out) / "truth.json", doc.dump(2) + "\n"); print_if_failed(status)) return kExitFailure;
  fmt::print("{}: {} camera images ({} mode, frame {}) and truth.json\n", o.out, r.camera_count(), o.mode, frame);
  return kExitOk;
}

}  // namespace

void add_sim_commands(CLI::App& app, int& result) {
  CLI::App* sim = app.add_subcommand("sim", "The simulated rig");
  sim->require_subcommand(1);
  auto options = std::make_shared<SnapshotOptions>();
  CLI::App* snap = sim->add_subcommand(
      "snapshot", "Write what each simulated camera sees as PNG, with the ground truth as truth.json");
  snap->add_option("--board", options->board, "a sim board file or folder")->required();
  snap->add_option("--mode", options->mode,
                   "ir: IR-pass filters in, illuminators on; visible: filters out, lights off, a "
                   "pattern projected; jig: the checkerboard on the bench")
      ->check(CLI::IsMember({"ir", "visible", "jig"}))
      ->capture_default_str();
  snap->add_option("--pattern", options->pattern,
                   "visible mode: the projector image (PNG; scaled to the projector). Default: a grid of circles");
  snap->add_option("--scenario", options->scenario, "a scenario file (docs/scenario.md): fingers and palms");
  snap->add_option("--frame", options->frame,
                   "camera frame number to capture (time = frame / fps). Default: the first frame "
                   "after the projector's latency");
  snap->add_option("--view", options->view, "jig mode: which checkerboard pose")->capture_default_str();
  snap->add_option("--sheet-width", options->sheet_width,
                   "scale cameras.png, the picture of all cameras, to this width (0: full size)");
  snap->add_option("--out", options->out, "folder to write into (created if needed)")->required();
  snap->callback([options, &result] { result = snapshot(*options); });
}

}  // namespace touchshell::cli
