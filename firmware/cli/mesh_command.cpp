// touchshell mesh info FILE, touchshell mesh convert IN OUT
#include <fmt/format.h>

#include "commands.h"
#include "touchshell/core/mesh.h"
#include "touchshell/core/mesh_io.h"

namespace touchshell::cli {

void add_mesh_commands(CLI::App& app, int& result) {
  CLI::App* mesh = app.add_subcommand("mesh", "Meshes: shells and scanned surfaces");
  mesh->require_subcommand(1);

  auto file = std::make_shared<std::string>();
  CLI::App* info = mesh->add_subcommand(
      "info", "Read an OBJ or PLY file and print its counts, bounding box and winding");
  info->add_option("FILE", *file, "an .obj or .ply file")->required();
  info->callback([file, &result] {
    auto loaded = read_mesh(*file);
    if (!loaded) {
      fmt::print(stderr, "{}\n", loaded.error().message);
      result = kExitFailure;
      return;
    }
    const auto box = bounding_box(*loaded);
    const auto orientation = check_orientation(*loaded);
    fmt::print("{}: {} vertices, {} triangles\n", *file, loaded->positions.size(),
               loaded->triangles.size());
    fmt::print("  bounding box: [{:.6g}, {:.6g}, {:.6g}] .. [{:.6g}, {:.6g}, {:.6g}]\n",
               box.min().x(), box.min().y(), box.min().z(), box.max().x(), box.max().y(),
               box.max().z());
    fmt::print("  edges: {} consistent, {} inconsistently wound, {} boundary, {} non-manifold\n",
               orientation.consistent_edges, orientation.inconsistent_edges,
               orientation.boundary_edges, orientation.non_manifold_edges);
    result = kExitOk;
  });

  auto in = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto ascii = std::make_shared<bool>(false);
  CLI::App* convert = mesh->add_subcommand(
      "convert", "Read a mesh and write it as OBJ or PLY (by the output's extension), with "
                 "normals computed from the winding");
  convert->add_option("IN", *in, "an .obj or .ply file")->required();
  convert->add_option("OUT", *out, "the .obj or .ply file to write")->required();
  convert->add_flag("--ascii", *ascii, "write PLY as text instead of binary");
  convert->callback([in, out, ascii, &result] {
    auto loaded = read_mesh(*in);
    auto format = mesh_format_for(*out);
    if (!loaded || !format) {
      fmt::print(stderr, "{}\n", !loaded ? loaded.error().message : format.error().message);
      result = kExitFailure;
      return;
    }
    const MeshFormat chosen =
        (*format == MeshFormat::ply_binary && *ascii) ? MeshFormat::ply_ascii : *format;
    if (auto status = write_mesh(*loaded, *out, chosen); !status) {
      fmt::print(stderr, "{}\n", status.error().message);
      result = kExitFailure;
      return;
    }
    fmt::print("{}: {} vertices, {} triangles\n", *out, loaded->positions.size(),
               loaded->triangles.size());
    result = kExitOk;
  });
}

}  // namespace touchshell::cli
