#pragma once
// The default head fitted to the sim board's true shell and drawn through its true projector
// on an offscreen context: the scene the render and patient golden-image tests draw, so that
// their pictures do not depend on a calibration. Made once per test program.

#include <opencv2/core.hpp>

#include "touchshell/render/content_fit.h"
#include "touchshell/render/gl_context.h"
#include "touchshell/render/projector_renderer.h"

namespace touchshell::testing {

struct TrueHeadScene {
  std::unique_ptr<render::GlContext> context;
  render::VirtualProjector projector;
  render::FittedHead fitted;
  std::unique_ptr<render::ProjectorRenderer> renderer;  // with the fitted head uploaded
};
TrueHeadScene& true_head_scene();

// The face with these weights, read back at a quarter of the projector's size each way (the
// golden images' size).
cv::Mat draw_face_quarter(const render::MorphWeights& weights);

// The box of the quarter-size image that holds the fitted skin within a face-coordinate box
// (render/head_generator.h: x to the patient's left, y up, mm).
cv::Rect face_box_quarter(double x0, double x1, double y0, double y1);

}  // namespace touchshell::testing
