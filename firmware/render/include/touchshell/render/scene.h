#pragma once
// What the projector shows, as one state the render thread draws each frame (DESIGN.md §5):
// the face, a full-screen picture (the calibration's patterns), the accuracy test's target,
// or the "calibration needed" screen; over the face, optionally, the touch mask as the paper
// drew it and a subtle ripple where a finger came down. Every display mode goes through the
// same renderer and the same present step.

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "touchshell/core/latest.h"
#include "touchshell/render/head_content.h"
#include "touchshell/render/projector_renderer.h"
#include "touchshell/render/render_loop.h"

namespace touchshell::render {

enum class Screen { face, image, target, calibration_needed };
const char* to_string(Screen screen);

struct TouchMark {
  Eigen::Vector3f gfx3 = Eigen::Vector3f::Zero();
  float diameter_mm = 14;
  double seconds_down = 0;  // since the finger came down: drives the ripple
};

struct SceneState {
  Screen screen = Screen::face;
  MorphWeights weights;                           // face
  std::vector<TouchMark> touches;                 // face: drawn if touch_mask or ripple
  bool touch_mask = false, ripple = false;
  cv::Mat image;                                  // image: grey or BGR, scaled to the output
  Eigen::Vector2d target_pro2 = Eigen::Vector2d::Zero();  // target: its centre in projector pixels
  std::string reason;                             // calibration_needed: why, in words
  std::string footer;                             // calibration_needed: small print at the bottom
};

// The "calibration needed" screen at the projector's size: a calm dark screen with the
// headline, the reason and what to do; `footer`, small at the bottom (the web certificate's
// fingerprint). Pure.
cv::Mat calibration_needed_picture(ImageSize size, const std::string& reason, const std::string& footer = "");
// The same kind of screen with any headline, detail and hint (e.g. "Recalibrating"). Pure.
cv::Mat status_picture(ImageSize size, const std::string& headline, const std::string& detail, const std::string& hint,
                       const std::string& footer = "");

// Draws `state` (after clearing). The face needs set_content first.
Status draw_scene(ProjectorRenderer& renderer, const SceneState& state);

// A draw step for RenderLoop that draws the newest state each frame without waiting for
// whoever publishes it; until the first state it shows "calibration needed" with `startup`.
DrawStep scene_draw_step(const Latest<SceneState>& latest, std::string startup = "starting up");

}  // namespace touchshell::render
