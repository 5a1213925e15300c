#pragma once
// The patient head as content: textured triangle meshes ("parts") with morph targets
// (blendshapes) and the landmarks that fit it to a shell. It is what a glTF 2.0 file holds
// (gltf_content.h) and what the default head generator makes (head_generator.h).
//
// Content frame: millimetres, +y up, the face looking toward +z, so +x is the patient's own
// left (glTF's axes, in mm instead of metres). After fitting (content_fit.h) the same
// structure holds GFX3 positions.
//
// Parts are drawn in layers (docs/rendering.md): the eyes and the mouth's inside under the
// skin, showing only through the skin's cut-outs (texture alpha < 0.5); the tongue over it.

#include <Eigen/Core>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "touchshell/core/mesh.h"
#include "touchshell/core/result.h"

namespace touchshell::render {

enum class PartLayer { under_skin, skin, over_skin };

// The names the loader looks for, and the layer each is drawn in.
inline constexpr const char* kSkinPart = "skin";
std::optional<PartLayer> part_layer(const std::string& part_name);  // empty: not a head part

struct MorphTarget {
  std::string name;
  std::vector<Eigen::Vector3f> deltas;  // per vertex of the part, added times the weight
};

struct ContentPart {
  std::string name;
  std::vector<Eigen::Vector3f> positions;
  std::vector<Eigen::Vector2f> uvs;  // glTF's: (0, 0) the texture's top-left
  std::vector<Triangle> triangles;
  std::vector<MorphTarget> morphs;
  cv::Mat texture;  // CV_8UC4 BGRA; empty: `colour` everywhere
  cv::Scalar colour = cv::Scalar(128, 128, 128, 255);
};

// Named points of the content, in its frame (or in GFX3 once fitted).
struct Landmarks {
  Eigen::Vector3f centre = Eigen::Vector3f::Zero();    // inside the head; the fit warps along rays from it
  Eigen::Vector3f nose_tip = Eigen::Vector3f::Zero();  // the face's most forward point
  // The face's other landmarks, by the names of face_landmarks.h ("mouth_corner_left", ...;
  // "left" is the patient's own), where the content has them: the fit puts each on the one
  // found on the scan. In glTF, empty nodes named "landmark.<name>".
  std::map<std::string, Eigen::Vector3f> face;
};

struct HeadContent {
  std::vector<ContentPart> parts;
  Landmarks landmarks;
};

using MorphWeights = std::map<std::string, float>;  // by morph target name; missing means 0

// The morph targets the default head has and the patient drives (docs/rendering.md has what
// each does). A user's content may have any subset; missing ones do nothing.
const std::vector<std::string>& standard_morph_names();

// A part's positions with its morph targets applied: base + sum(weight * delta). Weights
// are used as given (a blendshape may be driven past 1 on purpose) but must be finite.
std::vector<Eigen::Vector3f> morphed_positions(const ContentPart& part, const MorphWeights& weights);

// The checks a loaded or generated head must pass; the error names the part and what is
// wrong: a skin part, indices in range, one uv per vertex, one delta per vertex per target.
Status validate_content(const HeadContent& content);

// Which morph targets `content` has (over all parts), sorted.
std::vector<std::string> morph_names(const HeadContent& content);

// Poses used by the golden-image tests and `render snapshot --pose`: neutral, lips_spread,
// eyes_closed, gaze_left, gaze_right (the patient's own left and right), droop_left,
// droop_right, smile, jaw_open, tongue_out, surprise. Empty for an unknown name.
std::optional<MorphWeights> named_pose(const std::string& name);
const std::vector<std::string>& named_pose_names();

// The skin as a plain mesh (positions with the morphs applied), e.g. to ray-cast.
TriangleMesh skin_mesh(const HeadContent& content, const MorphWeights& weights = {});

}  // namespace touchshell::render
