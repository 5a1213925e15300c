// The board file's sim section: the simulated rig's cameras, projector, lights, shell,
// material, noise and checkerboard jig (board/README.md).
#include <fmt/format.h>

#include <Eigen/Geometry>
#include <cmath>

#include "board_reader.h"

namespace touchshell {
namespace board_file {
namespace {

const std::vector<std::pair<std::string_view, ShellKind>> kShellKinds = {
    {"procedural_head", ShellKind::procedural_head},
    {"cartoon_head", ShellKind::cartoon_head},
    {"plane", ShellKind::plane},
    {"mesh", ShellKind::mesh}};

// A camera's or projector's lens; its principal point defaults to the image's centre.
SimLens read_lens(ObjectReader& r, ImageSize size, Problems& problems) {
  SimLens lens;
  lens.focal_px = r.vec2("focal_px", std::nullopt, "focal lengths in pixels");
  lens.principal_point_px = r.vec2(
      "principal_point_px",
      Eigen::Vector2d((size.width - 1) / 2.0, (size.height - 1) / 2.0), "principal point in pixels");
  if (auto d = r.numbers("distortion", 5, false, "[k1, k2, p1, p2, k3] (OpenCV)", true)) {
    d->resize(5, 0.0);
    lens.distortion = {(*d)[0], (*d)[1], (*d)[2], (*d)[3], (*d)[4]};
  }
  if (!(lens.focal_px.x() > 0 && lens.focal_px.y() > 0)) {
    problems.add(r.field("focal_px"), "focal lengths must be positive");
  }
  return lens;
}

// `with_up`: cameras and projectors have an image whose up matters; lights do not.
SimPose read_pose(ObjectReader& r, Problems& problems, bool with_up = true) {
  SimPose pose;
  pose.position_mm = r.vec3("position_mm", std::nullopt, "position in mm");
  pose.look_at_mm = r.vec3("look_at_mm", std::nullopt, "the point looked at, in mm");
  if (with_up) pose.up = r.vec3("up", Eigen::Vector3d::UnitY(), "the up direction");
  const Eigen::Vector3d view = pose.look_at_mm - pose.position_mm;
  if (view.norm() < 1e-6) {
    problems.add(r.field("look_at_mm"), "must differ from position_mm");
  } else if (with_up && (pose.up.norm() < 1e-9 || view.normalized().cross(pose.up.normalized()).norm() < 1e-3)) {
    problems.add(r.field("up"), "must not be zero or parallel to the view direction");
  }
  return pose;
}

}  // namespace

SimShellConfig read_sim_shell(const json& value, const std::string& path, const std::filesystem::path& base_dir, Problems& problems) {
  SimShellConfig shell;
  ObjectReader s(value, path, problems);
  if (!s.ok()) return shell;
  shell.kind = s.choice("kind", std::optional<ShellKind>(ShellKind::procedural_head), kShellKinds, "shell kind");
  const std::string mesh =
      s.string("mesh", shell.kind == ShellKind::mesh ? std::nullopt : std::optional<std::string>(""), "a path to an .obj or .ply file");
  if (!mesh.empty()) {
    shell.mesh = resolve(base_dir, mesh);
    std::error_code ec;
    if (shell.kind != ShellKind::mesh) {
      problems.add(s.field("mesh"), "only used when kind is \"mesh\"");
    } else if (!std::filesystem::is_regular_file(shell.mesh, ec)) {
      problems.add(s.field("mesh"), fmt::format("no such file {}", shell.mesh.string()));
    }
  }
  shell.scale = s.number("scale", 1.0, 1e-6, 1e6, "mesh units to millimetres");
  shell.rotation_deg = s.vec3("rotation_deg", Eigen::Vector3d::Zero(), "rotation in degrees");
  shell.translation_mm = s.vec3("translation_mm", Eigen::Vector3d::Zero(), "translation in mm");
  if (s.has("cut_z_mm")) shell.cut_z_mm = s.number("cut_z_mm", std::nullopt, -1e4, 1e4, "the cut plane's z in mm");
  shell.subdivisions = s.integer("subdivisions", 0, 0, 4, "Loop subdivision levels (each multiplies the triangles by 4)");
  shell.face_seed = s.integer("face_seed", 0, 0, 1000000, "the procedural head's proportions by seed (0: the default face)");
  if (shell.face_seed != 0 && shell.kind != ShellKind::procedural_head) {
    problems.add(s.field("face_seed"), "only used when kind is \"procedural_head\"");
  }
  return shell;
}

// The "shells" list; without one, a single profile named after the board.
SimConfig read_sim(const json& value, const Board& board, const std::filesystem::path& base_dir,
                   Problems& problems) {
  SimConfig sim;
  ObjectReader r(value, "sim", problems);
  if (!r.ok()) return sim;
  sim.seed = static_cast<uint64_t>(r.integer("seed", 1, 0, 2147483647, "random seed"));
  sim.cameras_through_v4l2 = r.boolean("cameras_through_v4l2", false);

  if (const json* shell = r.member("shell", false, "the shell")) sim.shell = read_sim_shell(*shell, "sim.shell", base_dir, problems);

  const json& cameras = r.array("cameras", true, "one entry per board camera");
  if (cameras.size() != board.cameras.size()) {
    problems.add("sim.cameras", fmt::format("has {} entries but the board has {} cameras; "
                                            "give one per camera, in the same order",
                                            cameras.size(), board.cameras.size()));
  }
  sim.cameras = read_each<SimCameraConfig>(cameras, "sim.cameras", problems, [&](ObjectReader& c, size_t i, SimCameraConfig& cam) {
    const ImageSize size = i < board.cameras.size() ? board.cameras[i].resolution : ImageSize{};
    cam.lens = read_lens(c, size, problems);
    cam.pose = read_pose(c, problems);
    cam.vignetting = c.number("vignetting", cam.vignetting, 0, 1, "corner fall-off");
    cam.exposure_ms = c.number("exposure_ms", cam.exposure_ms, 0.01, 1000, "exposure in ms");
    cam.gain = c.number("gain", cam.gain, 0.01, 64, "analog gain");
  });

  if (const json* projector = r.member("projector", true, "the simulated projector")) {
    ObjectReader p(*projector, "sim.projector", problems);
    if (p.ok()) {
      const ImageSize size = board.projectors.empty() ? ImageSize{} : board.projectors[0].resolution;
      sim.projector.lens = read_lens(p, size, problems);
      sim.projector.pose = read_pose(p, problems);
      sim.projector.gamma = p.number("gamma", sim.projector.gamma, 1, 4, "display gamma");
      sim.projector.black_level = p.number("black_level", sim.projector.black_level, 0, 0.5, "black level");
      sim.projector.blur_px = p.number("blur_px", sim.projector.blur_px, 0, 20, "lens blur sigma in px");
      sim.projector.latency_frames =
          p.integer("latency_frames", sim.projector.latency_frames, 1, 10, "display latency in frames");
    }
  }

  const json& lights = r.array("ir_illuminators", false, "a list of IR illuminators");
  sim.ir_illuminators =
      read_each<SimIlluminatorConfig>(lights, "sim.ir_illuminators", problems, [&](ObjectReader& l, size_t, SimIlluminatorConfig& light) {
        light.pose = read_pose(l, problems, false);
        light.beam_deg = l.number("beam_deg", light.beam_deg, 1, 180, "beam width in degrees");
        light.power = l.number("power", light.power, 0, 100, "relative power");
        light.hot_spot = l.number("hot_spot", light.hot_spot, 0, 10, "relative hot-spot brightness");
      });

  if (const json* material = r.member("material", false, "the shell material")) {
    ObjectReader m(*material, "sim.material", problems);
    if (m.ok()) {
      auto& mat = sim.material;
      mat.transmittance = m.number("transmittance", mat.transmittance, 0, 1, "transmitted fraction");
      mat.scatter_mm = m.number("scatter_mm", mat.scatter_mm, 0, 50, "scatter blur sigma in mm");
      mat.background_distance_mm = m.number("background_distance_mm", mat.background_distance_mm,
                                            1, 1e5, "distance to the background in mm");
      mat.background_albedo = m.number("background_albedo", mat.background_albedo, 0, 1, "albedo");
    }
  }
  if (const json* noise = r.member("noise", false, "camera noise")) {
    ObjectReader n(*noise, "sim.noise", problems);
    if (n.ok()) {
      sim.noise.read_noise_dn = n.number("read_noise_dn", sim.noise.read_noise_dn, 0, 50, "read noise");
      sim.noise.shot_noise = n.number("shot_noise", sim.noise.shot_noise, 0, 1, "shot noise");
    }
  }
  if (const json* timing = r.member("camera_timing", false, "when the cameras capture and deliver")) {
    ObjectReader t(*timing, "sim.camera_timing", problems);
    if (t.ok()) {
      auto& c = sim.camera_timing;
      c.phase_spread_ms = t.number("phase_spread_ms", c.phase_spread_ms, 0, 1000, "phase spread in ms");
      c.drift_ppm = t.number("drift_ppm", c.drift_ppm, 0, 10000, "clock drift in ppm");
      c.trigger_jitter_us = t.number("trigger_jitter_us", c.trigger_jitter_us, 0, 10000, "trigger jitter in us");
      c.delivery_skew_ms = t.number("delivery_skew_ms", c.delivery_skew_ms, 0, 1000, "delivery skew in ms");
      c.delivery_jitter_ms = t.number("delivery_jitter_ms", c.delivery_jitter_ms, 0, 1000, "delivery jitter in ms");
    }
  }
  if (const json* jig = r.member("jig", false, "the checkerboard jig")) {
    ObjectReader j(*jig, "sim.jig", problems);
    if (j.ok()) {
      sim.jig.board = read_calibration_target(j, sim.jig.board, problems);
      sim.jig.views = j.integer("views", sim.jig.views, 1, 500, "number of board poses");
    }
  }
  return sim;
}


}  // namespace board_file

const char* to_string(ShellKind kind) { return board_file::name_of(kind, board_file::kShellKinds); }

}  // namespace touchshell
