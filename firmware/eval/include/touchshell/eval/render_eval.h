#pragma once
// Does drawing through the virtual projector land where the lookup table says? Dots are
// drawn at the table's surface points through the projector, shown by the sim projector in
// visible light, found in each sim camera's frame, and compared with the cameras' pixels the
// table gives for those points. With the true projector and table this measures the
// renderer; with a calibration's, the renderer and the calibration together.

#include <vector>

#include "touchshell/core/lookup_table.h"
#include "touchshell/render/projector_renderer.h"
#include "touchshell/sim/rig.h"

namespace touchshell::eval {

struct DotErrors {
  std::vector<double> px;  // one per dot seen by a camera: found minus where the table says
  int dots = 0;            // drawn
};

// Needs a current GL context on this thread. The rig is left in visible mode, showing black.
Result<DotErrors> render_dot_errors(sim::Rig& rig, const LookupTable& lut, const render::VirtualProjector& projector);

}  // namespace touchshell::eval
