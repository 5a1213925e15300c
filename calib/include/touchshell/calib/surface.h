#pragma once
// From triangulated circles to a dense surface, over the projector grid (the paper's way):
// drop points far from the rest (stray circles on the background), tessellate the grid into
// quads and drop quads whose normal turns sharply from their neighbours', then interpolate
// cubically (Catmull-Rom) over the grid into a dense, smooth mesh. Pure.

#include <map>
#include <set>
#include <vector>

#include "touchshell/calib/patterns.h"
#include "touchshell/core/mesh.h"
#include "touchshell/core/result.h"

namespace touchshell::calib {

struct SurfaceOptions {
  // Grid neighbours further apart than this many times the median spacing are not linked.
  double max_step_factor = 2.5;
  // Of the linked groups at least this fraction of the largest, the one nearest the cameras
  // is the shell: stray light lands beyond it.
  double min_group_fraction = 0.1;
  // Smaller groups of at least this many points belong to the shell too when they lie no
  // deeper than it: pieces its own folds cut off (Suzanne's ears and chin). "No deeper" is
  // a median distance to the cameras within the shell group's 95th percentile plus half its
  // depth range; the background lies well behind.
  int min_piece_points = 8;
  // A quad whose normal turns more than this from its neighbours' is dropped: a bad point,
  // or a quad bridging a crevice (Suzanne's eyeballs against their sockets) that the
  // interpolation would fill.
  double max_normal_change_deg = 25;
  int subdivisions = 4;  // dense samples per grid step (half a pitch with two shifts)
  Status check() const;
};

struct DenseSurface {
  TriangleMesh mesh;                 // GFX3, normals facing away from the cameras
  std::vector<Eigen::Vector2f> pro2; // per vertex: the projector pixel
  std::set<int> reliable_ids;        // circles that made it into the surface
  int quads = 0;
};

// `points`: circle ID -> GFX3. `cameras_centre`: a point among the cameras (camera 0's centre
// is the origin of GFX3).
Result<DenseSurface> build_surface(const CircleGrid& grid, const std::map<int, Eigen::Vector3d>& points,
                                   const Eigen::Vector3d& cameras_centre, const SurfaceOptions& options);

}  // namespace touchshell::calib
