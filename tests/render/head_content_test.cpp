// The head content without drawing it: the default head's parts and morph targets, the glTF
// round trip and the loader's errors, and fitting content to a scanned surface.
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <Eigen/Geometry>
#include <fstream>
#include <iterator>

#include "test_support.h"
#include "touchshell/render/content_fit.h"
#include "touchshell/render/gltf_content.h"
#include "touchshell/render/head_generator.h"

namespace touchshell::render {
namespace {

const HeadContent& head() {
  static const HeadContent h = generate_default_head();
  return h;
}

const ContentPart& part(const HeadContent& c, const std::string& name) {
  for (const ContentPart& p : c.parts) {
    if (p.name == name) return p;
  }
  throw std::runtime_error("no part " + name);
}

const MorphTarget& morph(const ContentPart& p, const std::string& name) {
  for (const MorphTarget& m : p.morphs) {
    if (m.name == name) return m;
  }
  throw std::runtime_error("no morph " + name + " on " + p.name);
}

// The vertex of a grid part whose texture position is nearest face coordinates (x, y).
size_t vertex_at(const ContentPart& p, double x, double y, double x0, double x1, double y0, double y1) {
  const Eigen::Vector2f uv(static_cast<float>((x - x0) / (x1 - x0)), static_cast<float>((y1 - y) / (y1 - y0)));
  size_t best = 0;
  for (size_t i = 0; i < p.uvs.size(); ++i) {
    if ((p.uvs[i] - uv).squaredNorm() < (p.uvs[best] - uv).squaredNorm()) best = i;
  }
  return best;
}

size_t skin_vertex(double x, double y) {
  const FaceLayout& L = default_face_layout();
  return vertex_at(part(head(), kSkinPart), x, y, L.x_min, L.x_max, L.y_min, L.y_max);
}

TEST(DefaultHead, HasEveryPartAndStandardMorphTarget) {
  ASSERT_TRUE(validate_content(head())) << validate_content(head()).error().message;
  for (const char* name : {"skin", "eye_L", "eye_R", "mouth", "tongue"}) EXPECT_NO_THROW(part(head(), name)) << name;
  const auto names = morph_names(head());
  for (const std::string& m : standard_morph_names()) {
    EXPECT_NE(std::find(names.begin(), names.end(), m), names.end()) << m;
    // Each moves something.
    float most = 0;
    for (const ContentPart& p : head().parts) {
      for (const MorphTarget& t : p.morphs) {
        if (t.name != m) continue;
        for (const Eigen::Vector3f& d : t.deltas) most = std::max(most, d.norm());
      }
    }
    EXPECT_GT(most, 1.5f) << m << " moves nothing";
  }
  EXPECT_FALSE(part(head(), kSkinPart).texture.empty());
}

TEST(DefaultHead, MorphTargetsMoveTheRightPlacesTheRightWay) {
  const ContentPart& skin = part(head(), kSkinPart);
  const FaceLayout& L = default_face_layout();
  // Content frame: +y up, +x the patient's left.
  const size_t upper_lip = skin_vertex(0, L.mouth_y + 2.5), lower_lip = skin_vertex(0, L.mouth_y - 2.5);
  EXPECT_GT(morph(skin, "lip_upper_up").deltas[upper_lip].y(), 3.0f);
  EXPECT_LT(morph(skin, "lip_lower_down").deltas[lower_lip].y(), -3.0f);
  EXPECT_LT(morph(skin, "jaw_open").deltas[lower_lip].y(), -6.0f);
  // Each side's half of a lip shape moves its own side, and the halves add up to the whole:
  // exactly along the face, within a millimetre on the curved skin (1.07 and 0.90 mm today,
  // at the midline, of the whole's 6 mm).
  for (const char* whole : {"lip_upper_up", "lip_lower_down", "lips_wide", "lips_pucker"}) {
    SCOPED_TRACE(whole);
    const std::string name = whole;
    const bool halves_only = name.starts_with("lips_");
    const auto& l = morph(skin, name + "_L").deltas;
    const auto& r = morph(skin, name + "_R").deltas;
    const size_t left_side = skin_vertex(L.mouth_half_width - 6, L.mouth_y + (name == "lip_lower_down" ? -2.5 : 2.5));
    EXPECT_GT(l[left_side].norm(), 1.0f);
    EXPECT_LT(r[left_side].norm(), 1e-6f);
    if (halves_only) continue;
    float worst = 0;
    for (size_t i = 0; i < l.size(); ++i) worst = std::max(worst, (l[i] + r[i] - morph(skin, name).deltas[i]).norm());
    EXPECT_LT(worst, 1.6f);
  }
  EXPECT_NEAR(morph(skin, "jaw_open").deltas[upper_lip].norm(), 0.0f, 1e-6f);
  // The left droop pulls the patient's left mouth corner down, leaves the right one and the
  // forehead alone (a central palsy spares the forehead).
  const size_t left_corner = skin_vertex(L.mouth_half_width, L.mouth_y), right_corner = skin_vertex(-L.mouth_half_width, L.mouth_y);
  EXPECT_LT(morph(skin, "droop_L").deltas[left_corner].y(), -4.0f);
  EXPECT_LT(morph(skin, "droop_L").deltas[right_corner].norm(), 0.5f);
  EXPECT_LT(morph(skin, "droop_L").deltas[skin_vertex(30, 40)].norm(), 0.05f);
  EXPECT_LT(morph(skin, "droop_R").deltas[right_corner].y(), -4.0f);
  // The upper lid closes down over the eye; the brow lifts.
  EXPECT_LT(morph(skin, "eyelid_upper_L").deltas[skin_vertex(L.eye_x, L.eye_half_height)].y(), -1.6 * L.eye_half_height);
  EXPECT_NEAR(morph(skin, "eyelid_upper_L").deltas[skin_vertex(-L.eye_x, L.eye_half_height)].norm(), 0.0f, 1e-6f);
  EXPECT_GT(morph(skin, "brow_raise_R").deltas[skin_vertex(-30, 16)].y(), 4.0f);
  // Gaze left moves the irises toward the patient's left.
  const ContentPart& eye = part(head(), "eye_L");
  const size_t iris = vertex_at(eye, L.eye_x, 0, L.eye_x - 16, L.eye_x + 16, -10, 10);
  EXPECT_GT(morph(eye, "gaze_left").deltas[iris].x(), 3.0f);
  EXPECT_LT(morph(eye, "gaze_right").deltas[iris].x(), -3.0f);
  // Each eye's pupil on its own: the left's rim moves in (constrict) or out (dilate); the
  // right eye has its own.
  const size_t rim = vertex_at(eye, L.eye_x + 2.4, 0, L.eye_x - 16, L.eye_x + 16, -10, 10);
  EXPECT_LT(morph(eye, "pupil_constrict_L").deltas[rim].x(), -1.2f);
  EXPECT_GT(morph(eye, "pupil_dilate_L").deltas[rim].x(), 1.2f);
  for (const MorphTarget& m : eye.morphs) EXPECT_FALSE(m.name.ends_with("_R")) << m.name;
  // The cheek puff spreads the left cheek's paint outward, and not the right's.
  const size_t cheek_out = skin_vertex(60, -42);
  EXPECT_GT(morph(skin, "cheek_puff_L").deltas[cheek_out].x(), 2.0f);
  EXPECT_LT(morph(skin, "cheek_puff_L").deltas[skin_vertex(-60, -42)].norm(), 0.01f);
  // Put out and turned, the tongue's tip goes to the patient's left or right.
  const ContentPart& tongue = part(head(), "tongue");
  size_t tip = 0;
  for (size_t i = 0; i < tongue.uvs.size(); ++i) {
    if (tongue.uvs[i].y() > tongue.uvs[tip].y()) tip = i;  // the lowest row: the tip
  }
  EXPECT_GT(morph(tongue, "tongue_left").deltas[tip].x(), 5.0f);
  EXPECT_LT(morph(tongue, "tongue_right").deltas[tip].x(), -5.0f);
}

TEST(MorphedPositions, AddWeightedDeltas) {
  ContentPart p;
  p.positions = {{0, 0, 0}, {1, 0, 0}};
  p.morphs = {{"a", {{0, 2, 0}, {0, 0, 0}}}, {"b", {{1, 0, 0}, {0, 0, 4}}}};
  const auto out = morphed_positions(p, {{"a", 0.5f}, {"b", -1.0f}, {"c", 3.0f}});
  EXPECT_TRUE(out[0].isApprox(Eigen::Vector3f(-1, 1, 0)));
  EXPECT_TRUE(out[1].isApprox(Eigen::Vector3f(1, 0, -4)));
}

TEST(NamedPose, KnowsItsPosesAndNoOthers) {
  for (const std::string& name : named_pose_names()) EXPECT_TRUE(named_pose(name)) << name;
  EXPECT_FALSE(named_pose("wink"));
  EXPECT_EQ(named_pose("droop_left")->at("droop_L"), 1.0f);
}

TEST(Gltf, RoundTripKeepsPartsMorphsTexturesAndLandmarks) {
  testing::TempDir dir;
  ASSERT_TRUE(write_head_glb(head(), dir / "head.glb"));
  auto back = read_head_glb(dir / "head.glb");
  ASSERT_TRUE(back) << back.error().message;
  ASSERT_EQ(back->parts.size(), head().parts.size());
  for (size_t k = 0; k < head().parts.size(); ++k) {
    const ContentPart &a = head().parts[k], &b = back->parts[k];
    EXPECT_EQ(a.name, b.name);
    ASSERT_EQ(a.positions.size(), b.positions.size());
    ASSERT_EQ(a.triangles, b.triangles);
    float worst = 0;
    for (size_t i = 0; i < a.positions.size(); ++i) worst = std::max(worst, (a.positions[i] - b.positions[i]).norm());
    EXPECT_LT(worst, 1e-3f) << a.name;
    ASSERT_EQ(a.morphs.size(), b.morphs.size());
    for (size_t m = 0; m < a.morphs.size(); ++m) {
      EXPECT_EQ(a.morphs[m].name, b.morphs[m].name);
      float d = 0;
      for (size_t i = 0; i < a.positions.size(); ++i) d = std::max(d, (a.morphs[m].deltas[i] - b.morphs[m].deltas[i]).norm());
      EXPECT_LT(d, 1e-3f) << a.morphs[m].name;
    }
    ASSERT_EQ(a.texture.size(), b.texture.size());
    EXPECT_EQ(cv::norm(a.texture, b.texture, cv::NORM_INF), 0.0) << a.name;  // PNG is lossless
  }
  EXPECT_LT((back->landmarks.nose_tip - head().landmarks.nose_tip).norm(), 1e-3f);
}

TEST(Gltf, ErrorsNameTheFileAndWhatIsWrong) {
  testing::TempDir dir;
  auto missing = read_head_glb(dir / "none.glb");
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().message.find("none.glb"), std::string::npos) << missing.error().message;
  testing::write_file(dir / "junk.glb", "glTF but not really");
  auto junk = read_head_glb(dir / "junk.glb");
  ASSERT_FALSE(junk);
  EXPECT_NE(junk.error().message.find("junk.glb"), std::string::npos);
  // Content without a skin is refused, and nothing is written.
  HeadContent no_skin = head();
  no_skin.parts.erase(no_skin.parts.begin());
  EXPECT_FALSE(write_head_glb(no_skin, dir / "x.glb"));
  EXPECT_FALSE(std::filesystem::exists(dir / "x.glb"));
  // Two parts of one name would be ambiguous (which skin?): refused.
  HeadContent twice = head();
  twice.parts.push_back(twice.parts.front());
  auto dup = validate_content(twice);
  ASSERT_FALSE(dup);
  EXPECT_NE(dup.error().message.find("two parts"), std::string::npos);
}

// A glTF binary of `json` (its JSON chunk, padded with spaces) and, when given, `binary`
// (its BIN chunk, padded with zeros).
std::string glb_of(std::string json, std::string binary = {}) {
  while (json.size() % 4 != 0) json += ' ';
  while (binary.size() % 4 != 0) binary += '\0';
  std::string out;
  const auto u32 = [&out](uint32_t v) { out.append(reinterpret_cast<const char*>(&v), 4); };
  u32(0x46546C67);  // "glTF"
  u32(2);
  u32(static_cast<uint32_t>(12 + 8 + json.size() + (binary.empty() ? 0 : 8 + binary.size())));
  u32(static_cast<uint32_t>(json.size()));
  u32(0x4E4F534A);  // "JSON"
  out += json;
  if (!binary.empty()) {
    u32(static_cast<uint32_t>(binary.size()));
    u32(0x004E4942);  // "BIN\0"
    out += binary;
  }
  return out;
}

// A one-triangle head with a 2 x 2 texture, as a .glb's bytes, and where its PNG starts.
std::pair<std::string, size_t> tiny_textured_head(const std::filesystem::path& dir) {
  HeadContent c;
  ContentPart skin;
  skin.name = kSkinPart;
  skin.positions = {{0, 0, 100}, {20, 0, 100}, {0, 20, 100}};
  skin.uvs = {{0, 0}, {1, 0}, {0, 1}};
  skin.triangles = {{0, 1, 2}};
  skin.texture = cv::Mat(2, 2, CV_8UC4, cv::Scalar(120, 150, 200, 255));
  c.parts.push_back(skin);
  c.landmarks.centre = {5, 5, 0};
  c.landmarks.nose_tip = {5, 5, 120};
  if (!write_head_glb(c, dir / "tiny.glb")) throw std::runtime_error("cannot write the tiny head");
  std::ifstream in(dir / "tiny.glb", std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const size_t png = bytes.find("\x89PNG\r\n\x1a\n");
  if (png == std::string::npos) throw std::runtime_error("the tiny head has no PNG");
  return {bytes, png};
}

// Textures are decoded by OpenCV (libpng, libjpeg-turbo) from a buffer view the reader has
// bounds-checked, not by tinygltf's stb_image, which read past a buffer under the fuzzer
// (docs/fuzzing.md): PNG and JPEG only, their sizes read from their headers and bounded
// before anything is decoded. The round trip above decodes PNGs through the same path.
TEST(Gltf, TexturesThatAreNotPngOrJpegOrAreHugeAreRefusedByName) {
  testing::TempDir dir;
  const auto [head_bytes, png] = tiny_textured_head(dir.path());
  ASSERT_TRUE(read_head_glb(dir / "tiny.glb")) << read_head_glb(dir / "tiny.glb").error().message;
  const auto with = [&](const std::string& name, const std::string& replacement) {
    std::string bytes = head_bytes;
    bytes.replace(png, replacement.size(), replacement);  // the same length: the views stay right
    testing::write_file(dir / name, bytes);
    return read_head_glb(dir / name);
  };
  auto gif = with("gif.glb", std::string("GIF89a\x02\x00\x02\x00", 10));
  ASSERT_FALSE(gif);
  EXPECT_NE(gif.error().message.find("part \"skin\": image 0"), std::string::npos) << gif.error().message;
  EXPECT_NE(gif.error().message.find("not a PNG or JPEG"), std::string::npos) << gif.error().message;
  // The PNG's header claiming 100000 x 100000 pixels (40 GB as BGRA).
  auto huge = with("huge.glb", std::string("\x89PNG\r\n\x1a\n\x00\x00\x00\x0dIHDR\x00\x01\x86\xa0\x00\x01\x86\xa0", 24));
  ASSERT_FALSE(huge);
  EXPECT_NE(huge.error().message.find("100000 x 100000 pixels; a texture is 1 to 8192"), std::string::npos) << huge.error().message;
  // A JPEG's frame header is found past the markers before it: 20000 wide is refused.
  auto wide = with("jpeg.glb", std::string("\xff\xd8\xff\xe0\x00\x04\x00\x00\xff\xc0\x00\x0b\x08\x00\x10\x4e\x20\x03", 18));
  ASSERT_FALSE(wide);
  EXPECT_NE(wide.error().message.find("20000 x 16 pixels; a texture"), std::string::npos) << wide.error().message;
}

// Sixty nodes, each naming the next twice as its child: walked as a tree that is 2^60 visits.
// glTF's nodes form trees, so the second parent is the error, at once.
TEST(Gltf, ANodeWithTwoParentsIsRefusedNotWalkedOnceForEachPath) {
  testing::TempDir dir;
  std::string nodes;
  for (int i = 0; i < 60; ++i) nodes += fmt::format("{}{{\"children\":[{},{}]}}", i == 0 ? "" : ",", i + 1, i + 1);
  nodes += ",{\"name\":\"leaf\"}";
  testing::write_file(dir / "dag.glb", glb_of(fmt::format("{{\"asset\":{{\"version\":\"2.0\"}},\"scenes\":[{{\"nodes\":[0]}}],\"nodes\":[{}]}}", nodes)));
  auto dag = read_head_glb(dir / "dag.glb");
  ASSERT_FALSE(dag);
  EXPECT_NE(dag.error().message.find("has two parents"), std::string::npos) << dag.error().message;
  // A cycle is still named as one.
  testing::write_file(dir / "cycle.glb", glb_of(R"({"asset":{"version":"2.0"},"scenes":[{"nodes":[0]}],"nodes":[{"children":[1]},{"children":[0]}]})"));
  auto cycle = read_head_glb(dir / "cycle.glb");
  ASSERT_FALSE(cycle);
  EXPECT_NE(cycle.error().message.find("its own ancestor"), std::string::npos) << cycle.error().message;
}

// A "scan": the content's own skin, front part only, moved by a known similarity.
struct KnownScan {
  TriangleMesh mesh;
  double scale;
  Eigen::Matrix3d rotation;
  Eigen::Vector3d translation;
};

KnownScan known_scan() {
  KnownScan k{{}, 1.08, Eigen::AngleAxisd(0.12, Eigen::Vector3d(0.2, 1, 0.3).normalized()).toRotationMatrix(), {12, -30, 410}};
  // Content frame to a camera-like frame: x right seen from behind, y down, z forward.
  const Eigen::Matrix3d to_camera = (Eigen::Matrix3d() << -1, 0, 0, 0, -1, 0, 0, 0, 1).finished();
  k.rotation = k.rotation * to_camera;
  const TriangleMesh skin = skin_mesh(head());
  std::vector<int> index(skin.positions.size(), -1);
  for (size_t i = 0; i < skin.positions.size(); ++i) {
    if (skin.positions[i].z() < 30) continue;  // what a projector behind the face would scan
    index[i] = static_cast<int>(k.mesh.positions.size());
    k.mesh.positions.push_back((k.scale * (k.rotation * skin.positions[i].cast<double>()) + k.translation).cast<float>());
  }
  for (const Triangle& t : skin.triangles) {
    if (index[t[0]] < 0 || index[t[1]] < 0 || index[t[2]] < 0) continue;
    k.mesh.triangles.push_back({static_cast<uint32_t>(index[t[0]]), static_cast<uint32_t>(index[t[1]]), static_cast<uint32_t>(index[t[2]])});
  }
  k.mesh.normals = vertex_normals(k.mesh.positions, k.mesh.triangles);
  return k;
}

TEST(ContentFit, RecoversAKnownPlacementAndPutsTheSkinOnTheScan) {
  const KnownScan k = known_scan();
  FaceFrame frame;
  frame.forward = k.rotation * Eigen::Vector3d::UnitZ();
  frame.up = k.rotation * Eigen::Vector3d::UnitY();
  // Start the fit a little off, as a real projector's axis would be.
  frame.forward = (Eigen::AngleAxisd(0.08, Eigen::Vector3d::UnitX()) * frame.forward).eval();
  // The surface fit alone: this scan is the content's own skin, a smooth egg with the face
  // painted on (its mouth a closed slit, no hollows at the eyes' corners), so the landmarks
  // found on it are not the painted ones. ContentFit.PutsTheFacesLandmarks... fits to shells.
  FitOptions surface_only;
  surface_only.pin_landmarks = false;
  auto fitted = fit_to_surface(head(), k.mesh, frame, surface_only);
  ASSERT_TRUE(fitted) << fitted.error().message;
  EXPECT_NEAR(fitted->report.scale, k.scale, 0.01);
  EXPECT_LT(fitted->report.icp_rms_mm, 0.1);
  // Every skin vertex on the scan lands where the known placement puts it.
  const ContentPart& skin = part(fitted->content, kSkinPart);
  const ContentPart& original = part(head(), kSkinPart);
  double worst = 0;
  size_t checked = 0;
  for (size_t i = 0; i < skin.positions.size(); ++i) {
    if (original.positions[i].z() < 45) continue;  // well inside the scan
    const Eigen::Vector3d expected = k.scale * (k.rotation * original.positions[i].cast<double>()) + k.translation;
    worst = std::max(worst, (skin.positions[i].cast<double>() - expected).norm());
    ++checked;
  }
  EXPECT_GT(checked, 5000u);
  EXPECT_LT(worst, 0.5);
  // A morph target slides over the scan: the moved point is still on it.
  const size_t lip = skin_vertex(0, default_face_layout().mouth_y + 2.5);
  const Eigen::Vector3d moved = (skin.positions[lip] + morph(skin, "lip_upper_up").deltas[lip]).cast<double>();
  const Eigen::Vector3d back = k.rotation.transpose() * (moved - k.translation) / k.scale;
  EXPECT_GT(morph(skin, "lip_upper_up").deltas[lip].norm(), 4.0f);
  const TriangleMesh template_skin = skin_mesh(head());
  double nearest = 1e9;
  for (const Eigen::Vector3f& p : template_skin.positions) nearest = std::min(nearest, (p.cast<double>() - back).norm());
  EXPECT_LT(nearest, 1.5);  // within a grid step of the surface's vertices
}

TEST(ContentFit, RefusesWhatCannotBeFitted) {
  TriangleMesh tiny;
  tiny.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  tiny.triangles = {{0, 1, 2}};
  auto few = fit_to_surface(head(), tiny, {});
  ASSERT_FALSE(few);
  EXPECT_NE(few.error().message.find("too few"), std::string::npos);
  FaceFrame parallel;
  parallel.up = parallel.forward;
  auto bad = fit_to_surface(head(), known_scan().mesh, parallel);
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("parallel"), std::string::npos);
}

}  // namespace
}  // namespace touchshell::render
