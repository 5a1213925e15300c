#pragma once
// PLY reading and writing, internal to mesh_io.
//
// Written here rather than taken from a library because none in Debian 12 fits: Assimp 5.2
// reads only the first triangle of each triangle strip and merges coincident vertices (so
// counts change), and would add 12.6 MB to the appliance's image for one format (Debian 12's
// libassimp5 9.8 MB and its libdraco7 2.8 MB installed, `apt-cache show`), RPly and happly are not packaged, and VTK, PCL and Open3D are large
// frameworks whose PLY readers also handle faces only. The format is small: a text header,
// then ASCII or binary records.

#include <filesystem>
#include <string>
#include <string_view>

#include "touchshell/core/mesh.h"
#include "touchshell/core/result.h"

namespace touchshell::ply {

// Parses a whole PLY file held in memory. Reads the vertex positions, "face" polygons
// (fan-triangulated, keeping their winding) and "tristrips" (unrolled with alternating
// winding, -1 restarting a strip). Other elements and properties are skipped. `name` is used
// in error messages. Normals are not computed here.
Result<TriangleMesh> parse(std::string_view bytes, const std::string& name);

// Serialises positions, normals (if any) and triangles; binary is little-endian.
std::string serialise(const TriangleMesh& mesh, bool binary);

}  // namespace touchshell::ply
