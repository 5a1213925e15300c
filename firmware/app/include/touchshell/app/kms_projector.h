#pragma once
// The projector on a box: a ProjectorOutput whose images go out through KMS (render's
// KmsOutput: EGL on GBM, page flips at vblank). It owns a thread that holds the output's GL
// context; show() hands it the newest image and returns at once, and the thread draws it
// full screen and flips at the next refresh. An image that arrives while one is waiting
// replaces it (DESIGN.md §5: the newest item, never a queue).
//
// Training's face is drawn offscreen, read back and shown here, so each frame crosses the
// CPU twice; presenting the render loop straight to KMS (render::present_by_kms) saves that
// and is not wired yet. Needs a DRM device with a display: built and its errors tested here,
// never run against a display in this project.

#include <memory>

#include "touchshell/core/board.h"
#include "touchshell/devices/projector_output.h"

namespace touchshell::app {

// Opens the board's KMS projector (its device, connector, resolution and refresh). Blocks
// until the output is set up; the error names the device and what is wrong.
Result<std::unique_ptr<ProjectorOutput>> open_kms_projector(const ProjectorConfig& config);

}  // namespace touchshell::app
