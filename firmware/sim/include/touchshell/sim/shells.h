#pragma once
// The shells of the simulated rig, in the rig frame (millimetres, +y up, the face looking
// toward +z, origin at the centre of the head). Faces are wound so that normals point out of
// the face, toward +z; the rig's cameras and projector sit behind, at negative z.

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "touchshell/core/board.h"
#include "touchshell/core/mesh.h"
#include "touchshell/core/result.h"

namespace touchshell::sim {

// How a procedural head's face differs from the default one, each a factor near 1.
struct FaceProportions {
  double face_length = 1;   // the whole head's height, and every feature's height with it
  double eye_spacing = 1;   // the eyes' distance from the midline (32 mm at 1)
  double nose_height = 1;   // the eyes' row to the nose tip (32 mm at 1, times face_length)
  double mouth_height = 1;  // the nose tip to the mouth (34.5 mm at 1, times face_length)
  // Each factor drawn uniformly from 0.8..1.2 by `seed`; the mouth is kept at least 22 mm
  // (times face_length) above the chin, so that the extremes still make a face.
  static FaceProportions varied(unsigned seed);
};
// A board's: `sim.shell.face_seed` drawn, or the default face for 0.
FaceProportions proportions_of(const SimShellConfig& config);

// A life-size face shell (chin to crown about 190 mm): an ellipsoidal mask open at the back,
// with nose, eye sockets, brows, cheeks, lips and chin. Its rim and the sides of the nose
// are nearly parallel to the projector's axis. The eye corners and the mouth's corners are
// small pits, as the canthi and the commissures are on a real face.
TriangleMesh procedural_head(const FaceProportions& proportions = {});
// A rounder, exaggerated head: big round nose, bulging eyes, wide mouth.
TriangleMesh cartoon_head();

// Where a shell's facial landmarks are, in the rig frame: the sim's truth, for evaluation
// and tests only (the product finds them from the scan, render/face_landmarks.h). Names as
// `face_landmark_names()` there: "left" is the patient's own left (+x). Points are on the
// surface: the feature's centre for the pits, the lips and the chin, the most forward point
// for the nose tip, where the profile bends most into a hollow between them for the
// subnasale and the stomion. Empty
// for shells without a face (the plane, a mesh: a mesh's landmarks are marked by hand).
struct ShellLandmark {
  std::string name;
  Eigen::Vector3d position_mm;
};
std::vector<ShellLandmark> procedural_head_landmarks(const FaceProportions& proportions = {});
std::vector<ShellLandmark> cartoon_head_landmarks();
// The landmarks of the shell a board asks for (placed as make_shell places it; the
// generated heads are never moved, and a procedural head has the board's face_seed), empty
// when the sim has no truth for them.
std::vector<ShellLandmark> shell_landmarks(const SimShellConfig& config);
// A flat 300 x 300 mm panel at z = 80 mm.
TriangleMesh plane_shell();

// The shell a board asks for, placed (mesh kind: scale, rotation, translation, cut) and
// with normals.
Result<TriangleMesh> make_shell(const SimShellConfig& config);

// Points on the face by name ("left_cheek" is the patient's own left, +x). A spot is looked
// up on the outer surface straight in front of it (a ray along -z).
struct NamedSpot {
  std::string name;
  Eigen::Vector2d xy_mm;
};
std::vector<NamedSpot> named_spots(ShellKind kind);

}  // namespace touchshell::sim
