#pragma once
// The simulator's ground truth: what a real rig would never tell. For evaluation code and
// tests only. calib/ and firmware/sense cannot see this header or link the simulator
// (cmake/TouchshellLayers.cmake enforces it; tests/layers/check_truth_isolation.cmake checks
// it).

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "touchshell/core/camera_model.h"
#include "touchshell/core/mesh.h"
#include "touchshell/core/rigid_transform.h"
#include "touchshell/devices/clock.h"
#include "touchshell/sim/jig_script.h"
#include "touchshell/sim/scenario.h"

namespace touchshell::sim {

struct CameraTruth {
  std::string name;
  CameraModel model;
  Rigid3d camera_from_rig;
};

struct ProjectorTruth {
  CameraModel model;
  Rigid3d projector_from_rig;
};

// One finger or palm at one instant.
struct ActorTruth {
  std::string name;
  ActorKind kind = ActorKind::finger;
  bool glove = false;
  Eigen::Vector3d contact_rig;    // the surface point under the actor (its contact point)
  Eigen::Vector3d contact_gfx3;   // the same point in GFX3 (camera 0's frame)
  Eigen::Vector3d normal_rig;     // the outward surface normal there
  double height_mm = 0;           // above the surface along the normal; 0 in contact
  // The projector pixel that lights the contact point, through the true projector; empty
  // when the projector cannot reach it.
  std::optional<Eigen::Vector2d> pro2;
};

struct JigTruth {
  int squares_x = 0, squares_y = 0;
  double square_mm = 0;
  // Board frame: inner corner (i, j) at (i * square_mm, j * square_mm, 0); z points away
  // from the printed face, so the cameras see the print from the board's -z side.
  std::vector<Rigid3d> rig_from_board;
  // The inner corners in board coordinates, row by row (i fastest), as calibration lists them.
  std::vector<Eigen::Vector3d> corners_board() const;
};

class Truth {
 public:
  virtual ~Truth() = default;
  virtual const std::vector<CameraTruth>& cameras() const = 0;
  virtual const ProjectorTruth& projector() const = 0;
  // GFX3 is the frame of camera 0.
  Rigid3d gfx3_from_rig() const { return cameras().front().camera_from_rig; }
  // The true shell, in the rig frame.
  virtual const TriangleMesh& surface_rig() const = 0;
  virtual std::vector<ActorTruth> actors_at(Nanoseconds t) const = 0;
  virtual const JigTruth& jig() const = 0;
  // Where the scripted person holds the board at t; nullopt when nobody moves it.
  virtual std::optional<JigScriptState> jig_script_at(Nanoseconds t) const = 0;
};

}  // namespace touchshell::sim
