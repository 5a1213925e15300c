#include "touchshell/core/mesh_io.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <fstream>
#include <numeric>
#include <sstream>

#include "test_support.h"

namespace touchshell {
namespace {

using testing::TempDir;
using testing::write_file;

// What the OBJ file itself says, read independently of Assimp: the vertex positions and how
// many triangles its polygons make.
struct ObjFacts {
  std::vector<Eigen::Vector3f> positions;
  std::vector<Eigen::Vector3f> normals;  // vn lines, in file order
  size_t triangles = 0;
};

ObjFacts read_obj_facts(const std::filesystem::path& path) {
  ObjFacts facts;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream s(line);
    std::string tag;
    s >> tag;
    if (tag == "v") {
      float x, y, z;
      s >> x >> y >> z;
      facts.positions.emplace_back(x, y, z);
    } else if (tag == "vn") {
      float x, y, z;
      s >> x >> y >> z;
      facts.normals.emplace_back(x, y, z);
    } else if (tag == "f") {
      size_t corners = 0;
      std::string corner;
      while (s >> corner) ++corners;
      facts.triangles += corners - 2;
    }
  }
  return facts;
}

Eigen::AlignedBox3f box_of(const std::vector<Eigen::Vector3f>& points) {
  Eigen::AlignedBox3f box;
  for (const auto& p : points) box.extend(p);
  return box;
}

TEST(ReadMesh, IgeaHasTheFilesCountsBoxAndConsistentOutwardNormals) {
  TOUCHSHELL_REQUIRE_SHARED_MESH(path, "igea.obj");
  auto mesh = read_mesh(path);
  ASSERT_TRUE(mesh) << mesh.error().message;
  EXPECT_EQ(mesh->positions.size(), 134345u);
  EXPECT_EQ(mesh->triangles.size(), 268686u);
  const ObjFacts facts = read_obj_facts(path);
  EXPECT_EQ(mesh->positions.size(), facts.positions.size());
  EXPECT_EQ(mesh->triangles.size(), facts.triangles);
  // The file stores 6 decimals; floats keep them.
  EXPECT_TRUE(bounding_box(*mesh).isApprox(box_of(facts.positions), 1e-6f));
  EXPECT_NEAR(bounding_box(*mesh).sizes().y(), 0.1f, 0.03f);  // "about 0.1 tall" (SOURCES.md)

  const auto orientation = check_orientation(*mesh);
  EXPECT_EQ(orientation.inconsistent_edges, 0u);
  // The face looks toward +z: the normals of the frontmost vertices (the nose tip) do too.
  std::vector<size_t> order(mesh->positions.size());
  std::iota(order.begin(), order.end(), 0);
  std::partial_sort(order.begin(), order.begin() + 50, order.end(), [&](size_t a, size_t b) {
    return mesh->positions[a].z() > mesh->positions[b].z();
  });
  for (size_t k = 0; k < 50; ++k) EXPECT_GT(mesh->normals[order[k]].z(), 0.5f);
}

TEST(ReadMesh, SuzanneTriangulatesQuadsAndNormalsFaceOutward) {
  TOUCHSHELL_REQUIRE_SHARED_MESH(path, "suzanne.obj");
  auto mesh = read_mesh(path);
  ASSERT_TRUE(mesh) << mesh.error().message;
  const ObjFacts facts = read_obj_facts(path);
  EXPECT_EQ(mesh->positions.size(), 507u);
  EXPECT_EQ(mesh->triangles.size(), facts.triangles);  // 500 faces, quads split in two
  EXPECT_GT(mesh->triangles.size(), 500u);
  EXPECT_EQ(check_orientation(*mesh).inconsistent_edges, 0u);
  // Our normals, computed from the winding, agree with the ones Blender wrote into the file
  // (suzanne.obj pairs v i with vn i), matched by position. Blender's are smooth normals
  // with other weights, so they differ by some degrees, but never by a flip.
  ASSERT_EQ(facts.normals.size(), facts.positions.size());
  size_t agreeing = 0;
  for (size_t i = 0; i < mesh->positions.size(); ++i) {
    const auto it = std::find(facts.positions.begin(), facts.positions.end(), mesh->positions[i]);
    ASSERT_NE(it, facts.positions.end());
    const Eigen::Vector3f file_normal = facts.normals[it - facts.positions.begin()].normalized();
    agreeing += mesh->normals[i].dot(file_normal) > 0.5f ? 1 : 0;
  }
  EXPECT_GE(agreeing, mesh->positions.size() * 95 / 100);
  const Eigen::Vector3f centre = bounding_box(*mesh).center();
  size_t outward = 0;
  for (size_t i = 0; i < mesh->positions.size(); ++i) {
    outward += mesh->normals[i].dot(mesh->positions[i] - centre) > 0 ? 1 : 0;
  }
  // Suzanne is not convex (eye sockets, ears, the brow), so not every normal points away
  // from the centre, but the large majority must; an inverted mesh would give ~10%.
  EXPECT_GT(outward, mesh->positions.size() * 8 / 10);
}

// The same square, 4 vertices and 2 triangles, in each PLY flavour.
std::string ply_header(const std::string& format) {
  return "ply\nformat " + format + " 1.0\nelement vertex 4\nproperty float x\n"
         "property float y\nproperty float z\n";
}

std::string ascii_ply(bool strips) {
  std::string s = ply_header("ascii");
  if (strips) {
    s += "element tristrips 1\nproperty list int int vertex_indices\nend_header\n";
  } else {
    s += "element face 2\nproperty list uchar int vertex_indices\nend_header\n";
  }
  s += "0 0 0\n1 0 0\n0 1 0\n1 1 0\n";
  s += strips ? "4 0 1 2 3\n" : "3 0 1 2\n3 2 1 3\n";
  return s;
}

std::string binary_ply(bool strips) {
  std::string s = ply_header("binary_little_endian");
  s += strips ? "element tristrips 1\nproperty list int int vertex_indices\nend_header\n"
              : "element face 2\nproperty list uchar int vertex_indices\nend_header\n";
  const float v[12] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0};
  s.append(reinterpret_cast<const char*>(v), sizeof v);
  auto put_int = [&](int32_t i) { s.append(reinterpret_cast<const char*>(&i), 4); };
  if (strips) {
    put_int(4);
    for (int i : {0, 1, 2, 3}) put_int(i);
  } else {
    for (const auto& tri : {std::array{0, 1, 2}, std::array{2, 1, 3}}) {
      s.push_back(3);
      for (int i : tri) put_int(i);
    }
  }
  return s;
}

struct PlyCase {
  const char* name;
  std::string bytes;
};
void PrintTo(const PlyCase& c, std::ostream* os) { *os << c.name; }

class PlyFlavour : public ::testing::TestWithParam<PlyCase> {};

INSTANTIATE_TEST_SUITE_P(
    Flavours, PlyFlavour,
    ::testing::Values(PlyCase{"ascii_faces", ascii_ply(false)}, PlyCase{"ascii_strips", ascii_ply(true)},
                      PlyCase{"binary_faces", binary_ply(false)},
                      PlyCase{"binary_strips", binary_ply(true)}),
    [](const auto& test_info) { return std::string(test_info.param.name); });

TEST_P(PlyFlavour, ReadsTheSquareWithUpwardNormals) {
  TempDir dir;
  write_file(dir / "square.ply", GetParam().bytes);
  auto mesh = read_mesh(dir / "square.ply");
  ASSERT_TRUE(mesh) << mesh.error().message;
  EXPECT_EQ(mesh->positions.size(), 4u);
  ASSERT_EQ(mesh->triangles.size(), 2u);
  // A strip alternates its winding; unrolled, both triangles face the same way (+z).
  for (const auto& n : mesh->normals) EXPECT_NEAR(n.z(), 1.0f, 1e-6f);
  EXPECT_EQ(check_orientation(*mesh).inconsistent_edges, 0u);
}

TEST(ReadMesh, StripWithRestartMakesSeparateRuns) {
  TempDir dir;
  std::string s = "ply\nformat ascii 1.0\nelement vertex 6\nproperty float x\nproperty float y\n"
                  "property float z\nelement tristrips 1\nproperty list int int vertex_indices\n"
                  "end_header\n0 0 0\n1 0 0\n0 1 0\n5 0 0\n6 0 0\n5 1 0\n7 0 1 2 -1 3 4 5\n";
  write_file(dir / "strips.ply", s);
  auto mesh = read_mesh(dir / "strips.ply");
  ASSERT_TRUE(mesh) << mesh.error().message;
  EXPECT_EQ(mesh->triangles.size(), 2u);  // one triangle per run, none across the restart
}

TEST(WriteMesh, RoundTripsThroughEachFormat) {
  TempDir dir;
  TriangleMesh original;
  // A small bumpy grid: enough vertices to catch reordering or dropped faces.
  const int n = 12;
  for (int y = 0; y < n; ++y) {
    for (int x = 0; x < n; ++x) {
      original.positions.emplace_back(x * 1.5f, y * 1.5f, 0.3f * std::sin(0.7f * x) * std::cos(0.5f * y));
    }
  }
  for (int y = 0; y + 1 < n; ++y) {
    for (int x = 0; x + 1 < n; ++x) {
      const uint32_t a = y * n + x, b = a + 1, c = a + n, d = c + 1;
      original.triangles.push_back({a, b, c});
      original.triangles.push_back({c, b, d});
    }
  }
  original.normals = vertex_normals(original.positions, original.triangles);

  for (auto [name, format] : {std::pair{"m.obj", MeshFormat::obj},
                              std::pair{"a.ply", MeshFormat::ply_ascii},
                              std::pair{"b.ply", MeshFormat::ply_binary}}) {
    SCOPED_TRACE(name);
    ASSERT_TRUE(write_mesh(original, dir / name, format));
    auto back = read_mesh(dir / name);
    ASSERT_TRUE(back) << back.error().message;
    ASSERT_EQ(back->positions.size(), original.positions.size());
    ASSERT_EQ(back->triangles.size(), original.triangles.size());
    // Vertex order may change; each triangle's corners must come back, in the same winding.
    auto key = [](const TriangleMesh& m, const Triangle& t) {
      std::array<std::array<float, 3>, 3> c;
      for (int k = 0; k < 3; ++k) c[k] = {m.positions[t[k]].x(), m.positions[t[k]].y(), m.positions[t[k]].z()};
      std::rotate(c.begin(), std::min_element(c.begin(), c.end()), c.end());  // keeps winding
      return c;
    };
    std::vector<std::array<std::array<float, 3>, 3>> a, b;
    for (const auto& t : original.triangles) a.push_back(key(original, t));
    for (const auto& t : back->triangles) b.push_back(key(*back, t));
    std::sort(a.begin(), a.end());
    std::sort(b.begin(), b.end());
    // Text formats print floats with enough digits for these exact binary fractions.
    for (size_t i = 0; i < a.size(); ++i) {
      for (int k = 0; k < 3; ++k) {
        for (int j = 0; j < 3; ++j) EXPECT_NEAR(a[i][k][j], b[i][k][j], 1e-5f);
      }
    }
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "m.mtl"));  // no material file beside the OBJ
}

TEST(ReadMesh, ErrorsNameTheFileAndTheProblem) {
  TempDir dir;
  auto missing = read_mesh(dir / "nope.obj");
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().message.find("nope.obj: no such mesh file"), std::string::npos);

  auto wrong_ext = read_mesh(dir / "head.stl");
  ASSERT_FALSE(wrong_ext);
  EXPECT_NE(wrong_ext.error().message.find("unsupported mesh format '.stl'"), std::string::npos);

  const std::string header = ply_header("ascii") + "element face 1\nproperty list uchar int vertex_indices\nend_header\n";
  write_file(dir / "garbage.ply", header + "0 0 0\n1 0 0\nthis is not a mesh\n");
  auto garbage = read_mesh(dir / "garbage.ply");
  ASSERT_FALSE(garbage);
  EXPECT_NE(garbage.error().message.find("garbage.ply: vertex 2 of 4: 'this' is not a number"), std::string::npos)
      << garbage.error().message;

  write_file(dir / "short.ply", header + "0 0 0\n1 0 0\n0 1 0\n");
  auto truncated = read_mesh(dir / "short.ply");
  ASSERT_FALSE(truncated);
  EXPECT_NE(truncated.error().message.find("vertex 3 of 4: the file ends early"), std::string::npos)
      << truncated.error().message;

  write_file(dir / "index.ply", header + "0 0 0\n1 0 0\n0 1 0\n1 1 0\n3 0 1 9\n");
  auto bad_index = read_mesh(dir / "index.ply");
  ASSERT_FALSE(bad_index);
  EXPECT_NE(bad_index.error().message.find("triangle 0 uses vertex 9, but there are only 4"), std::string::npos)
      << bad_index.error().message;

  write_file(dir / "frac.ply", header + "0 0 0\n1 0 0\n0 1 0\n1 1 0\n3 0 1 2.5\n");
  EXPECT_FALSE(read_mesh(dir / "frac.ply"));

  write_file(dir / "count.ply", "ply\nformat ascii 1.0\nelement vertex abc\nend_header\n");
  auto bad_count = read_mesh(dir / "count.ply");
  ASSERT_FALSE(bad_count);
  EXPECT_NE(bad_count.error().message.find("header line 3: expected 'element NAME COUNT'"), std::string::npos)
      << bad_count.error().message;

  write_file(dir / "lying.ply", ply_header("ascii") + "element face 1000000000000\nproperty list uchar int "
                                "vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n1 1 0\n");
  auto lying = read_mesh(dir / "lying.ply");
  ASSERT_FALSE(lying);
  EXPECT_NE(lying.error().message.find("claims 1000000000000 records"), std::string::npos) << lying.error().message;
}

TEST(MeshFormatFor, PicksByExtension) {
  EXPECT_EQ(*mesh_format_for("a/b.OBJ"), MeshFormat::obj);
  EXPECT_EQ(*mesh_format_for("b.ply"), MeshFormat::ply_binary);
  EXPECT_FALSE(mesh_format_for("b.gltf"));
}

}  // namespace
}  // namespace touchshell
