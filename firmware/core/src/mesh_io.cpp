#include "touchshell/core/mesh_io.h"

#include <fmt/format.h>
#include <tiny_obj_loader.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <fstream>
#include <sstream>
#include <system_error>

#include "ply_format.h"
#include "touchshell/core/atomic_file.h"
#include "touchshell/core/log.h"

namespace touchshell {
namespace {

spdlog::logger& logger() {
  static spdlog::logger& l = log::category("mesh");
  return l;
}

std::string lower_extension(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

Result<TriangleMesh> read_obj(const std::filesystem::path& path) {
  tinyobj::ObjReaderConfig config;
  config.triangulate = true;  // fans polygons, keeping their winding
  config.vertex_color = false;
  config.mtl_search_path = "";  // materials are not used; a missing .mtl is no error
  tinyobj::ObjReader reader;
  if (!reader.ParseFromFile(path.string(), config)) {
    return make_error(fmt::format("{}: cannot read OBJ: {}", path.string(), reader.Error()));
  }
  if (!reader.Warning().empty()) logger().debug("{}: {}", path.string(), reader.Warning());
  TriangleMesh mesh;
  const auto& v = reader.GetAttrib().vertices;
  mesh.positions.reserve(v.size() / 3);
  for (size_t i = 0; i + 2 < v.size(); i += 3) mesh.positions.emplace_back(v[i], v[i + 1], v[i + 2]);
  for (const auto& shape : reader.GetShapes()) {
    size_t offset = 0;
    for (const unsigned corners : shape.mesh.num_face_vertices) {
      if (corners == 3) {
        const auto& idx = shape.mesh.indices;
        const int a = idx[offset].vertex_index, b = idx[offset + 1].vertex_index, c = idx[offset + 2].vertex_index;
        if (a < 0 || b < 0 || c < 0) {
          return make_error(fmt::format("{}: a face refers to a vertex that is not there", path.string()));
        }
        mesh.triangles.push_back({static_cast<uint32_t>(a), static_cast<uint32_t>(b), static_cast<uint32_t>(c)});
      }
      offset += corners;
    }
  }
  return mesh;
}

Result<TriangleMesh> read_ply(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream buffer;
  buffer << in.rdbuf();
  if (!in && !in.eof()) return make_error(fmt::format("{}: cannot read", path.string()));
  return ply::parse(buffer.str(), path.string());
}

std::string serialise_obj(const TriangleMesh& mesh) {
  // Written by hand: tinyobjloader only reads. 9 significant digits round-trip floats.
  const bool normals = mesh.normals.size() == mesh.positions.size() && !mesh.normals.empty();
  std::string out = "# written by touchshell\n";
  for (const auto& p : mesh.positions) out += fmt::format("v {:.9g} {:.9g} {:.9g}\n", p.x(), p.y(), p.z());
  if (normals) {
    for (const auto& n : mesh.normals) out += fmt::format("vn {:.9g} {:.9g} {:.9g}\n", n.x(), n.y(), n.z());
  }
  for (const Triangle& t : mesh.triangles) {
    if (normals) {
      out += fmt::format("f {0}//{0} {1}//{1} {2}//{2}\n", t[0] + 1, t[1] + 1, t[2] + 1);
    } else {
      out += fmt::format("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1);
    }
  }
  return out;
}

}  // namespace

Result<TriangleMesh> read_mesh(const std::filesystem::path& path) {
  const std::string ext = lower_extension(path);
  if (ext != ".obj" && ext != ".ply") {
    return make_error(fmt::format("{}: unsupported mesh format '{}' (use .obj or .ply)",
                                  path.string(), ext));
  }
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    return make_error(fmt::format("{}: no such mesh file", path.string()));
  }
  if (access(path.c_str(), R_OK) != 0) {
    return make_error(fmt::format("{}: mesh file is not readable", path.string()));
  }
  auto mesh = ext == ".obj" ? read_obj(path) : read_ply(path);
  if (!mesh) return mesh;
  if (mesh->triangles.empty()) {
    return make_error(fmt::format("{}: mesh has no triangles", path.string()));
  }
  if (auto status = validate_mesh(*mesh); !status) {
    return make_error(fmt::format("{}: {}", path.string(), status.error().message));
  }
  mesh->normals = vertex_normals(mesh->positions, mesh->triangles);
  logger().debug("{}: {} vertices, {} triangles", path.string(), mesh->positions.size(),
                 mesh->triangles.size());
  return mesh;
}

Result<MeshFormat> mesh_format_for(const std::filesystem::path& path) {
  const std::string ext = lower_extension(path);
  if (ext == ".obj") return MeshFormat::obj;
  if (ext == ".ply") return MeshFormat::ply_binary;
  return make_error(
      fmt::format("{}: unsupported mesh format '{}' (use .obj or .ply)", path.string(), ext));
}

Status write_mesh(const TriangleMesh& mesh, const std::filesystem::path& path, MeshFormat format) {
  if (auto status = validate_mesh(mesh); !status) {
    return make_error(fmt::format("{}: not writing an invalid mesh: {}", path.string(),
                                  status.error().message));
  }
  const std::string bytes = format == MeshFormat::obj ? serialise_obj(mesh)
                                                      : ply::serialise(mesh, format == MeshFormat::ply_binary);
  return write_file_atomically(path, bytes);
}

}  // namespace touchshell
