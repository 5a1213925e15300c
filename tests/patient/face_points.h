#pragma once
// Points on the default head's skin for the patient's tests: where a finger at face
// coordinates (x toward the patient's left, y up, mm; render/head_generator.h) touches.

#include <Eigen/Core>

#include "touchshell/render/head_content.h"
#include "touchshell/render/head_generator.h"

namespace touchshell::patient::face {

inline const render::HeadContent& default_head() {
  static const render::HeadContent h = render::generate_default_head();
  return h;
}

// The skin's rest position nearest face coordinates (x, y).
inline Eigen::Vector3f skin_at(double x, double y) {
  const render::ContentPart& skin = default_head().parts.front();
  const render::FaceLayout& L = render::default_face_layout();
  const Eigen::Vector2f uv(static_cast<float>((x - L.x_min) / (L.x_max - L.x_min)), static_cast<float>((L.y_max - y) / (L.y_max - L.y_min)));
  size_t best = 0;
  for (size_t i = 0; i < skin.uvs.size(); ++i) {
    if ((skin.uvs[i] - uv).squaredNorm() < (skin.uvs[best] - uv).squaredNorm()) best = i;
  }
  return skin.positions[best];
}

}  // namespace touchshell::patient::face
