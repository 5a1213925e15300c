#pragma once
// Drawing through the virtual projector: the calibrated projector's K, lens distortion, pose
// and resolution, so that what is drawn at a GFX3 point lands on the shell where the lookup
// table says that point is lit. The vertex shader applies the whole camera model per vertex
// (the pinhole, then the lens's radial and tangential terms), not just an off-axis frustum;
// depth uses the frustum of gl_projection's near and far planes.
//
// Needs a current GlContext on this thread; draws into an offscreen framebuffer of the
// projector's size and reads it back as an image, which a present step then shows.

#include <Eigen/Core>
#include <memory>
#include <opencv2/core.hpp>
#include <vector>

#include "touchshell/core/camera_model.h"
#include "touchshell/core/mesh.h"
#include "touchshell/core/result.h"
#include "touchshell/core/rigid_transform.h"
#include "touchshell/render/head_content.h"

namespace touchshell::render {

struct VirtualProjector {
  CameraModel model;            // K, distortion and resolution, from the calibration
  Rigid3d projector_from_gfx3;  // its pose
  double near_mm = 50, far_mm = 3000;
};

class ProjectorRenderer {
 public:
  static Result<std::unique_ptr<ProjectorRenderer>> create(const VirtualProjector& projector);
  ~ProjectorRenderer();
  ProjectorRenderer(const ProjectorRenderer&) = delete;
  ProjectorRenderer& operator=(const ProjectorRenderer&) = delete;

  ImageSize size() const { return size_; }

  // Clears colour and depth.
  Status clear(const cv::Scalar& bgr = cv::Scalar(0, 0, 0));
  // A surface in GFX3, lit from the projector (brighter where it faces it), with depth.
  Status draw_mesh(const TriangleMesh& mesh_gfx3, const cv::Scalar& bgr);
  // Round dots of `diameter_px` at GFX3 points, without depth test.
  Status draw_dots(const std::vector<Eigen::Vector3f>& gfx3, float diameter_px, const cv::Scalar& bgr);
  // Discs (or thin rings) of a size in millimetres on the surface at GFX3 points, scaled by
  // their distance from the projector: the touch overlay. alpha < 1 blends them in.
  struct SurfaceMark {
    Eigen::Vector3f gfx3;
    float diameter_mm = 10;
  };
  Status draw_marks(const std::vector<SurfaceMark>& marks, bool ring, const cv::Scalar& bgr, float alpha = 1);
  // The head: uploaded once (the buffers, textures and triangles stay on the GPU), then drawn
  // each frame with its morph targets at `weights` (applied on the CPU, sparse, and the
  // positions streamed). Layers as head_content.h says; `gain` scales the colours.
  Status set_content(const HeadContent& content);
  bool has_content() const { return !parts_.empty(); }
  Status draw_content(const MorphWeights& weights, float gain = 1);
  // The accuracy test's visual target: three rings and a crosshair centred on a PRO2 pixel.
  Status draw_target(const Eigen::Vector2d& pro2, const cv::Scalar& bgr);
  // An image over the whole output (patterns, the "calibration needed" screen), CV_8UC1 or
  // CV_8UC3 of any size, scaled to fit.
  Status draw_image(const cv::Mat& image);
  // What was drawn: CV_8UC3 (BGR), the projector's size, row 0 at the top.
  Result<cv::Mat> read_back();
  // Copies what was drawn onto the context's default framebuffer (a KMS output's window
  // surface), the same way up; the present step then swaps.
  Status blit_to_default_framebuffer();

 private:
  ProjectorRenderer() = default;
  Status draw_overlay(const std::vector<float>& triangles_px, const cv::Scalar& bgr);
  Status draw_points(const std::vector<Eigen::Vector3f>& gfx3, const std::vector<float>& diameters_px, float diameter_px, int mode,
                     const cv::Scalar& bgr, float alpha);
  void release_content();
  struct SparseMorph {
    std::string name;
    std::vector<uint32_t> vertices;
    std::vector<Eigen::Vector3f> deltas;
  };
  struct GpuPart {
    PartLayer layer = PartLayer::skin;
    ContentPart source;  // base positions and colour
    std::vector<SparseMorph> morphs;
    unsigned vertex_array = 0, positions = 0, uvs = 0, indices = 0, texture = 0;
    int index_count = 0;
  };
  std::vector<GpuPart> parts_;
  ImageSize size_;
  VirtualProjector projector_;
  unsigned framebuffer_ = 0, colour_ = 0, depth_ = 0;
  unsigned scene_program_ = 0, overlay_program_ = 0, image_program_ = 0, content_program_ = 0;
  unsigned vertex_array_ = 0, buffer_ = 0, index_buffer_ = 0, texture_ = 0;
};

}  // namespace touchshell::render
