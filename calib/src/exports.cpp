#include "touchshell/calib/exports.h"

#include <fmt/format.h>
#include <tiny_gltf.h>

#include <cstring>
#include <nlohmann/json.hpp>

#include "touchshell/calib/camera_files.h"

namespace touchshell::calib {

using nlohmann::json;

Status write_lut_csv(const LookupTable& lut, const std::vector<std::string>& camera_names, int step, std::ostream& out) {
  if (step < 1) return make_error("lut export: the step must be at least 1");
  if (static_cast<int>(camera_names.size()) != lut.camera_count()) {
    return make_error(fmt::format("lut export: {} camera names for a table with {} cameras", camera_names.size(),
                                  lut.camera_count()));
  }
  for (const auto& name : camera_names) out << name << "_x," << name << "_y,";
  out << "projector_u,projector_v,x_mm,y_mm,z_mm\n";
  const ImageSize size = lut.projector_size();
  for (int y = 0; y < size.height; y += step) {
    for (int x = 0; x < size.width; x += step) {
      auto s = lut.projector(x, y);
      if (!s) continue;
      std::string row;
      for (int c = 0; c < lut.camera_count(); ++c) {
        const auto& p = s->cam2[static_cast<size_t>(c)];
        row += p ? fmt::format("{:.3f},{:.3f},", p->x(), p->y()) : std::string(",,");
      }
      row += fmt::format("{},{},{:.3f},{:.3f},{:.3f}\n", x, y, s->gfx3.x(), s->gfx3.y(), s->gfx3.z());
      out << row;
    }
  }
  if (!out) return make_error("lut export: writing failed");
  return {};
}

Status write_surface_glb(const TriangleMesh& surface, const std::filesystem::path& file) {
  if (surface.normals.size() != surface.positions.size() || surface.triangles.empty()) {
    return make_error("glTF export: the surface needs triangles and one normal per vertex");
  }
  tinygltf::Model model;
  tinygltf::Buffer buffer;
  const size_t vertex_bytes = surface.positions.size() * 12;
  const size_t index_bytes = surface.triangles.size() * 12;
  buffer.data.resize(2 * vertex_bytes + index_bytes);
  Eigen::Vector3f low = surface.positions.front(), high = low;
  for (size_t i = 0; i < surface.positions.size(); ++i) {
    std::memcpy(buffer.data.data() + 12 * i, surface.positions[i].data(), 12);
    std::memcpy(buffer.data.data() + vertex_bytes + 12 * i, surface.normals[i].data(), 12);
    low = low.cwiseMin(surface.positions[i]);
    high = high.cwiseMax(surface.positions[i]);
  }
  std::memcpy(buffer.data.data() + 2 * vertex_bytes, surface.triangles.data(), index_bytes);
  model.buffers.push_back(buffer);
  auto view = [&](size_t offset, size_t length, int target) {
    tinygltf::BufferView v;
    v.buffer = 0;
    v.byteOffset = offset;
    v.byteLength = length;
    v.target = target;
    model.bufferViews.push_back(v);
    return static_cast<int>(model.bufferViews.size() - 1);
  };
  auto accessor = [&](int buffer_view, int component, size_t count, int type) {
    tinygltf::Accessor a;
    a.bufferView = buffer_view;
    a.componentType = component;
    a.count = count;
    a.type = type;
    model.accessors.push_back(a);
    return static_cast<int>(model.accessors.size() - 1);
  };
  const int positions = accessor(view(0, vertex_bytes, TINYGLTF_TARGET_ARRAY_BUFFER), TINYGLTF_COMPONENT_TYPE_FLOAT,
                                 surface.positions.size(), TINYGLTF_TYPE_VEC3);
  model.accessors[static_cast<size_t>(positions)].minValues = {low.x(), low.y(), low.z()};
  model.accessors[static_cast<size_t>(positions)].maxValues = {high.x(), high.y(), high.z()};
  const int normals = accessor(view(vertex_bytes, vertex_bytes, TINYGLTF_TARGET_ARRAY_BUFFER), TINYGLTF_COMPONENT_TYPE_FLOAT,
                               surface.positions.size(), TINYGLTF_TYPE_VEC3);
  const int indices = accessor(view(2 * vertex_bytes, index_bytes, TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER),
                               TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT, surface.triangles.size() * 3, TINYGLTF_TYPE_SCALAR);
  tinygltf::Primitive primitive;
  primitive.attributes["POSITION"] = positions;
  primitive.attributes["NORMAL"] = normals;
  primitive.indices = indices;
  primitive.mode = TINYGLTF_MODE_TRIANGLES;
  tinygltf::Mesh mesh;
  mesh.name = "touchshell_surface";
  mesh.primitives.push_back(primitive);
  model.meshes.push_back(mesh);
  tinygltf::Node node;
  node.mesh = 0;
  node.name = "surface_gfx3_mm";
  model.nodes.push_back(node);
  tinygltf::Scene scene;
  scene.nodes.push_back(0);
  model.scenes.push_back(scene);
  model.defaultScene = 0;
  model.asset.version = "2.0";
  model.asset.generator = "touchshell";
  tinygltf::TinyGLTF writer;
  if (!writer.WriteGltfSceneToFile(&model, file.string(), false, false, false, true)) {
    return make_error(fmt::format("{}: cannot write the glTF file", file.string()));
  }
  return {};
}

namespace {

// GFX3 is an OpenCV-style frame (x right, y down, z forward, right-handed). Unity's is
// left-handed with y up: mirror y. Unreal's is left-handed with x forward, y right, z up.
Eigen::Vector3d unity_from_gfx3(const Eigen::Vector3d& v) { return {v.x(), -v.y(), v.z()}; }
Eigen::Vector3d unreal_from_gfx3(const Eigen::Vector3d& v) { return {v.z(), v.x(), -v.y()}; }
json vec(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

json device(const LutView& d, double near_mm, double far_mm) {
  const auto& k = d.model.intrinsics();
  const double w = d.model.size().width, h = d.model.size().height;
  const Rigid3d gfx3_from_device = d.from_gfx3.inverse();
  const Eigen::Vector3d centre = gfx3_from_device.translation;
  const Eigen::Vector3d forward = gfx3_from_device.rotation * Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d up = gfx3_from_device.rotation * -Eigen::Vector3d::UnitY();
  const Eigen::Matrix4d gl = gl_projection(d.model, near_mm, far_mm);
  json gl_rows = json::array();
  for (int i = 0; i < 4; ++i) gl_rows.push_back({gl(i, 0), gl(i, 1), gl(i, 2), gl(i, 3)});
  // The physical camera: a sensor of the image's aspect, the focal length in sensor units,
  // and the lens shift as a fraction of the sensor (x right, y up).
  const double sensor_height_mm = 24.0;
  const double sensor_width_mm = sensor_height_mm * w / h;
  const json physical = {{"sensor_size_mm", {sensor_width_mm, sensor_height_mm}},
                         {"focal_length_mm", k.fy * sensor_height_mm / h},
                         {"lens_shift", {(k.cx - (w - 1) / 2) / w, ((h - 1) / 2 - k.cy) / h}},
                         {"vertical_fov_deg", 2 * std::atan(h / (2 * k.fy)) * 180 / M_PI},
                         {"aspect", w / h},
                         {"focal_aspect_fy_over_fx", k.fy / k.fx}};
  return {{"name", d.name},
          {"opencv", {{"model", to_json(d.model)}, {"from_gfx3", to_json(d.from_gfx3)}}},
          {"opengl_projection", {{"near_mm", near_mm}, {"far_mm", far_mm}, {"matrix_row_major", gl_rows}}},
          {"unity",
           {{"position_m", vec(unity_from_gfx3(centre) / 1000)},
            {"forward", vec(unity_from_gfx3(forward))},
            {"up", vec(unity_from_gfx3(up))},
            {"physical_camera", physical}}},
          {"unreal",
           {{"location_cm", vec(unreal_from_gfx3(centre) / 10)},
            {"forward", vec(unreal_from_gfx3(forward))},
            {"up", vec(unreal_from_gfx3(up))},
            {"physical_camera", physical}}}};
}

}  // namespace

json engine_calibration(const std::vector<LutView>& cameras, const LutView& projector, double near_mm, double far_mm) {
  json out = {{"format", 1},
              {"frame", "GFX3: camera 0's frame, millimetres, x right, y down, z forward (right-handed)"},
              {"cameras", json::array()}};
  for (const auto& c : cameras) out["cameras"].push_back(device(c, near_mm, far_mm));
  out["projector"] = device(projector, near_mm, far_mm);
  return out;
}

}  // namespace touchshell::calib
