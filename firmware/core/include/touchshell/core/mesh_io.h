#pragma once
// Mesh files: OBJ (read with tinyobjloader) and PLY (ASCII and binary; faces, polygons and
// triangle strips).

#include <filesystem>

#include "touchshell/core/mesh.h"
#include "touchshell/core/result.h"

namespace touchshell {

// Reads every triangle of the file into one mesh (polygons are fan-triangulated, strips are
// unrolled, points and lines are dropped). The vertices are the file's, in its order, so
// counts and indices match the file. Normals are computed from the winding, not taken from
// the file, so that they always agree with it.
Result<TriangleMesh> read_mesh(const std::filesystem::path& path);

enum class MeshFormat { obj, ply_ascii, ply_binary };

// Picks the format from the extension (.obj, .ply: binary).
Result<MeshFormat> mesh_format_for(const std::filesystem::path& path);

// Writes positions, normals (if present) and triangles. The file appears whole or not at
// all: it is written beside the target and renamed over it.
Status write_mesh(const TriangleMesh& mesh, const std::filesystem::path& path, MeshFormat format);

}  // namespace touchshell
