#pragma once
// The default patient head, made procedurally so that the project owns its content: a
// life-size face (skin with cut-outs for the eyes and mouth, eyeballs, the mouth's inside
// with teeth and gums, a tongue), every standard morph target (head_content.h) and painted
// textures. `touchshell content generate` writes it as .glb; a user can open that in Blender,
// change it and load their own.
//
// The skin is a grid over "face coordinates" (x, y) in millimetres along the surface: x to
// the patient's left, y up, (0, 0) between the eyes. Each grid point lies on an ellipsoid
// with facial features added along the ray from the head's centre. A morph target moves
// points in face coordinates and back onto the same surface, so a blendshape slides the
// painted face over the shell instead of lifting it off: on a rigid shell, sliding is what a
// projected face can do.

#include "touchshell/render/head_content.h"

namespace touchshell::render {

struct HeadGeneratorOptions {
  double grid_mm = 1.5;            // skin grid spacing in face coordinates
  double texture_px_per_mm = 4.0;  // skin texture resolution
  unsigned seed = 7;               // skin texture's mottling
};

// Where the default head's features are, in face coordinates (mm).
struct FaceLayout {
  double eye_x = 32, eye_half_width = 13, eye_half_height = 5.5;  // eyes at (+-eye_x, 0)
  double mouth_y = -70, mouth_half_width = 25;
  double nose_tip_y = -46;
  double x_min = -148, x_max = 148, y_min = -140, y_max = 130;  // the skin's extent
};
const FaceLayout& default_face_layout();

HeadContent generate_default_head(const HeadGeneratorOptions& options = {});

}  // namespace touchshell::render
