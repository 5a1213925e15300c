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

// A life-size face shell (chin to crown about 190 mm): an ellipsoidal mask open at the back,
// with nose, eye sockets, brows, cheeks, lips and chin. Its rim and the sides of the nose
// are nearly parallel to the projector's axis.
TriangleMesh procedural_head();
// A rounder, exaggerated head: big round nose, bulging eyes, wide mouth.
TriangleMesh cartoon_head();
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
