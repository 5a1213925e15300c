#include "touchshell/render/head_content.h"

#include "touchshell/render/face_landmarks.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <set>

namespace touchshell::render {

std::optional<PartLayer> part_layer(const std::string& name) {
  if (name == kSkinPart) return PartLayer::skin;
  if (name == "eye_L" || name == "eye_R" || name == "mouth") return PartLayer::under_skin;
  if (name == "tongue") return PartLayer::over_skin;
  return std::nullopt;
}

const std::vector<std::string>& standard_morph_names() {
  static const std::vector<std::string> names = {
      // skin
      "lip_upper_up", "lip_lower_down", "lip_upper_up_L", "lip_upper_up_R", "lip_lower_down_L", "lip_lower_down_R", "jaw_open",
      "lips_wide_L", "lips_wide_R", "lips_pucker_L", "lips_pucker_R", "smile_L", "smile_R", "droop_L", "droop_R", "cheek_puff_L", "cheek_puff_R",
      "eyelid_upper_L", "eyelid_upper_R", "eyelid_lower_L", "eyelid_lower_R", "eye_wide_L", "eye_wide_R", "brow_raise_L",
      "brow_raise_R", "brow_lower_L", "brow_lower_R", "nose_wrinkle",
      // eyes
      "gaze_left", "gaze_right", "gaze_up", "gaze_down", "pupil_dilate_L", "pupil_dilate_R", "pupil_constrict_L", "pupil_constrict_R",
      // tongue
      "tongue_out", "tongue_left", "tongue_right"};
  return names;
}

std::vector<Eigen::Vector3f> morphed_positions(const ContentPart& part, const MorphWeights& weights) {
  std::vector<Eigen::Vector3f> out = part.positions;
  for (const MorphTarget& m : part.morphs) {
    const auto w = weights.find(m.name);
    if (w == weights.end() || w->second == 0.0f || !std::isfinite(w->second)) continue;
    const float k = w->second;
    for (size_t i = 0; i < out.size() && i < m.deltas.size(); ++i) out[i] += k * m.deltas[i];
  }
  return out;
}

Status validate_content(const HeadContent& content) {
  bool skin = false;
  std::set<std::string> seen;
  for (const ContentPart& p : content.parts) {
    if (!seen.insert(p.name).second) return make_error(fmt::format("content: two parts are named \"{}\"; join them into one", p.name));
    if (p.name == kSkinPart) skin = true;
    if (p.positions.empty() || p.triangles.empty()) return make_error(fmt::format("content: part \"{}\" has no triangles", p.name));
    if (p.uvs.size() != p.positions.size()) {
      return make_error(fmt::format("content: part \"{}\" has {} texture coordinates for {} vertices", p.name, p.uvs.size(), p.positions.size()));
    }
    for (size_t t = 0; t < p.triangles.size(); ++t) {
      for (uint32_t i : p.triangles[t]) {
        if (i >= p.positions.size()) return make_error(fmt::format("content: part \"{}\" triangle {} uses vertex {} of {}", p.name, t, i, p.positions.size()));
      }
    }
    for (const Eigen::Vector3f& x : p.positions) {
      if (!x.allFinite()) return make_error(fmt::format("content: part \"{}\" has a vertex that is not finite", p.name));
    }
    for (const MorphTarget& m : p.morphs) {
      if (m.deltas.size() != p.positions.size()) {
        return make_error(fmt::format("content: morph target \"{}\" of part \"{}\" has {} deltas for {} vertices", m.name, p.name, m.deltas.size(), p.positions.size()));
      }
    }
    if (!p.texture.empty() && p.texture.type() != CV_8UC4) return make_error(fmt::format("content: part \"{}\" has a texture that is not 8-bit BGRA", p.name));
  }
  if (!skin) return make_error(fmt::format("content: no part named \"{}\" (the face's surface)", kSkinPart));
  for (const auto& [name, at] : content.landmarks.face) {
    if (!face_landmark_from_name(name) || name == "nose_tip") {
      return make_error(fmt::format("content: \"landmark.{}\" is not a face landmark the fit knows (one of: {})", name,
                                    fmt::join(face_landmark_names().begin() + 1, face_landmark_names().end(), ", ")));
    }
    if (!at.allFinite()) return make_error(fmt::format("content: landmark \"{}\" is not finite", name));
  }
  if (!content.landmarks.centre.allFinite() || !content.landmarks.nose_tip.allFinite()) {
    return make_error("content: the head's centre or nose tip is not finite");
  }
  return {};
}

std::vector<std::string> morph_names(const HeadContent& content) {
  std::set<std::string> names;
  for (const ContentPart& p : content.parts) {
    for (const MorphTarget& m : p.morphs) names.insert(m.name);
  }
  return {names.begin(), names.end()};
}

const std::vector<std::string>& named_pose_names() {
  static const std::vector<std::string> names = {"neutral",     "lips_spread", "eyes_closed", "gaze_left", "gaze_right", "droop_left",
                                                 "droop_right", "smile",       "jaw_open",    "tongue_out", "surprise"};
  return names;
}

std::optional<MorphWeights> named_pose(const std::string& name) {
  if (name == "neutral") return MorphWeights{};
  if (name == "lips_spread") return MorphWeights{{"lip_upper_up", 1}, {"lip_lower_down", 1}};
  if (name == "eyes_closed") return MorphWeights{{"eyelid_upper_L", 1}, {"eyelid_upper_R", 1}};
  if (name == "gaze_left") return MorphWeights{{"gaze_left", 1}};
  if (name == "gaze_right") return MorphWeights{{"gaze_right", 1}};
  if (name == "droop_left") return MorphWeights{{"droop_L", 1}};
  if (name == "droop_right") return MorphWeights{{"droop_R", 1}};
  if (name == "smile") return MorphWeights{{"smile_L", 1}, {"smile_R", 1}, {"lips_wide_L", 0.4f}, {"lips_wide_R", 0.4f}};
  if (name == "jaw_open") return MorphWeights{{"jaw_open", 1}};
  if (name == "tongue_out") return MorphWeights{{"jaw_open", 0.5f}, {"tongue_out", 1}};
  if (name == "surprise") return MorphWeights{{"brow_raise_L", 1}, {"brow_raise_R", 1}, {"eye_wide_L", 1}, {"eye_wide_R", 1}, {"jaw_open", 0.6f}};
  return std::nullopt;
}

TriangleMesh skin_mesh(const HeadContent& content, const MorphWeights& weights) {
  TriangleMesh mesh;
  for (const ContentPart& p : content.parts) {
    if (p.name != kSkinPart) continue;
    mesh.positions = morphed_positions(p, weights);
    mesh.triangles = p.triangles;
    mesh.normals = vertex_normals(mesh.positions, mesh.triangles);
  }
  return mesh;
}

}  // namespace touchshell::render
