#include "touchshell/render/projector_renderer.h"

#include <GLES3/gl3.h>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <opencv2/imgproc.hpp>

#include "touchshell/render/gl_context.h"

namespace touchshell::render {
namespace {

// The projector's camera model per vertex: GFX3 -> the projector's frame (x right, y down,
// z forward) -> normalised -> the lens -> pixels -> clip space. Depth: the frustum of near
// and far along z, as gl_projection has it. Shared by the scene's and the content's shaders.
constexpr const char* kProjectGlsl = R"(
uniform mat4 u_view;
uniform vec4 u_k;      // fx fy cx cy
uniform vec4 u_lens;   // k1 k2 p1 p2
uniform float u_k3;
uniform vec2 u_size;   // width height
uniform vec2 u_depth;  // near far
vec4 project(vec3 gfx3) {
  vec4 p = u_view * vec4(gfx3, 1.0);
  float z = p.z;
  vec2 x = p.xy / z;
  float r2 = dot(x, x);
  float radial = 1.0 + r2 * (u_lens.x + r2 * (u_lens.y + r2 * u_k3));
  vec2 d = x * radial + vec2(2.0 * u_lens.z * x.x * x.y + u_lens.w * (r2 + 2.0 * x.x * x.x),
                             u_lens.z * (r2 + 2.0 * x.y * x.y) + 2.0 * u_lens.w * x.x * x.y);
  vec2 pixel = vec2(u_k.x * d.x + u_k.z, u_k.y * d.y + u_k.w);
  vec2 ndc = vec2((pixel.x + 0.5) / u_size.x * 2.0 - 1.0, 1.0 - (pixel.y + 0.5) / u_size.y * 2.0);
  float n = u_depth.x, f = u_depth.y;
  float z_ndc = (f + n - 2.0 * f * n / z) / (f - n);
  return vec4(ndc * z, z_ndc * z, z);
}
)";

constexpr const char* kSceneVertexBody = R"(
uniform float u_point_size;
in vec3 a_position;
in vec3 a_normal;
in float a_size;  // a point's own diameter in pixels; 0: u_point_size
out vec3 v_normal;
void main() {
  gl_Position = project(a_position);
  gl_PointSize = a_size > 0.0 ? a_size : u_point_size;
  v_normal = mat3(u_view) * a_normal;
}
)";

// mode 0: flat; 1: lit from the projector (its view direction is +z); 2: a round dot; 3: a
// thin ring, blended at u_alpha.
constexpr const char* kSceneFragment = R"(#version 300 es
precision mediump float;
uniform vec3 u_colour;
uniform int u_mode;
uniform float u_alpha;
in vec3 v_normal;
out vec4 colour;
void main() {
  float r = length(gl_PointCoord - vec2(0.5));
  if (u_mode == 2 && r > 0.5) discard;
  if (u_mode == 3 && (r > 0.5 || r < 0.42)) discard;
  float light = u_mode == 1 ? 0.25 + 0.75 * abs(normalize(v_normal).z) : 1.0;
  colour = vec4(u_colour * light, u_mode == 3 ? u_alpha : 1.0);
}
)";

// Textured content (the head's parts): unlit, since the projected light is the face's colour;
// texels with alpha below 0.5 are cut-outs.
constexpr const char* kContentVertexBody = R"(
in vec3 a_position;
in vec2 a_uv;
out vec2 v_uv;
void main() {
  gl_Position = project(a_position);
  v_uv = a_uv;
}
)";
constexpr const char* kContentFragment = R"(#version 300 es
precision mediump float;
uniform sampler2D u_texture;
uniform vec4 u_colour;
uniform int u_textured;
uniform float u_gain;
in vec2 v_uv;
out vec4 colour;
void main() {
  vec4 c = u_textured == 1 ? texture(u_texture, v_uv) : u_colour;
  if (c.a < 0.5) discard;
  colour = vec4(c.rgb * u_gain, 1.0);
}
)";

// 2D overlays in projector pixels (pixel centres at whole numbers).
constexpr const char* kOverlayVertex = R"(#version 300 es
uniform vec2 u_size;
in vec2 a_pixel;
void main() {
  gl_Position = vec4((a_pixel.x + 0.5) / u_size.x * 2.0 - 1.0, 1.0 - (a_pixel.y + 0.5) / u_size.y * 2.0, 0.0, 1.0);
}
)";
constexpr const char* kOverlayFragment = R"(#version 300 es
precision mediump float;
uniform vec3 u_colour;
out vec4 colour;
void main() { colour = vec4(u_colour, 1.0); }
)";

// A texture over the whole output, row 0 of the image at the top.
constexpr const char* kImageVertex = R"(#version 300 es
in vec2 a_corner;
out vec2 v_uv;
void main() {
  v_uv = vec2(a_corner.x * 0.5 + 0.5, 0.5 - a_corner.y * 0.5);  // texture row 0 is the image's top
  gl_Position = vec4(a_corner, 0.0, 1.0);
}
)";
constexpr const char* kImageFragment = R"(#version 300 es
precision mediump float;
uniform sampler2D u_image;
in vec2 v_uv;
out vec4 colour;
void main() { colour = vec4(texture(u_image, v_uv).rgb, 1.0); }
)";

// A vertex shader with the camera model in front of its body.
std::string projecting(const char* body) { return std::string("#version 300 es\n") + kProjectGlsl + body; }

Result<GLuint> compile(GLenum type, const std::string& text, const char* name) {
  const GLuint shader = glCreateShader(type);
  if (shader == 0) return make_error(fmt::format("render: glCreateShader({}) failed", name));
  const char* source = text.c_str();
  glShaderSource(shader, 1, &source, nullptr);
  glCompileShader(shader);
  GLint ok = 0;
  glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[2048] = {};
    glGetShaderInfoLog(shader, sizeof log, nullptr, log);
    glDeleteShader(shader);
    return make_error(fmt::format("render: glCompileShader({}) failed: {}", name, log));
  }
  return shader;
}

Result<GLuint> program(const std::string& vertex, const std::string& fragment, const char* name) {
  auto v = compile(GL_VERTEX_SHADER, vertex, name);
  if (!v) return v.error();
  auto f = compile(GL_FRAGMENT_SHADER, fragment, name);
  if (!f) return f.error();
  const GLuint p = glCreateProgram();
  glAttachShader(p, *v);
  glAttachShader(p, *f);
  glLinkProgram(p);
  glDeleteShader(*v);
  glDeleteShader(*f);
  GLint ok = 0;
  glGetProgramiv(p, GL_LINK_STATUS, &ok);
  if (!ok) {
    char log[2048] = {};
    glGetProgramInfoLog(p, sizeof log, nullptr, log);
    glDeleteProgram(p);
    return make_error(fmt::format("render: glLinkProgram({}) failed: {}", name, log));
  }
  return p;
}

void set_colour(GLuint p, const cv::Scalar& bgr) {
  glUniform3f(glGetUniformLocation(p, "u_colour"), static_cast<float>(bgr[2] / 255), static_cast<float>(bgr[1] / 255),
              static_cast<float>(bgr[0] / 255));
}

// Triangles (pixel coordinates) of a ring from radius r0 to r1 about c.
void ring(std::vector<float>& out, const Eigen::Vector2d& c, double r0, double r1) {
  constexpr int kSteps = 96;
  for (int i = 0; i < kSteps; ++i) {
    const double a0 = 2 * std::numbers::pi * i / kSteps, a1 = 2 * std::numbers::pi * (i + 1) / kSteps;
    const Eigen::Vector2d p00 = c + r0 * Eigen::Vector2d(std::cos(a0), std::sin(a0)), p01 = c + r1 * Eigen::Vector2d(std::cos(a0), std::sin(a0));
    const Eigen::Vector2d p10 = c + r0 * Eigen::Vector2d(std::cos(a1), std::sin(a1)), p11 = c + r1 * Eigen::Vector2d(std::cos(a1), std::sin(a1));
    for (const Eigen::Vector2d& p : {p00, p01, p11, p00, p11, p10}) {
      out.push_back(static_cast<float>(p.x()));
      out.push_back(static_cast<float>(p.y()));
    }
  }
}

void rectangle(std::vector<float>& out, double x0, double y0, double x1, double y1) {
  for (const auto& [x, y] : {std::pair{x0, y0}, {x1, y0}, {x1, y1}, {x0, y0}, {x1, y1}, {x0, y1}}) {
    out.push_back(static_cast<float>(x));
    out.push_back(static_cast<float>(y));
  }
}

}  // namespace

Result<std::unique_ptr<ProjectorRenderer>> ProjectorRenderer::create(const VirtualProjector& projector) {
  const ImageSize size = projector.model.size();
  if (size.width < 1 || size.height < 1) return make_error("render: the projector has no resolution");
  if (!(projector.near_mm > 0 && projector.far_mm > projector.near_mm)) return make_error("render: need 0 < near < far");
  std::unique_ptr<ProjectorRenderer> r(new ProjectorRenderer);
  r->size_ = size;
  r->projector_ = projector;
  glGenFramebuffers(1, &r->framebuffer_);
  glBindFramebuffer(GL_FRAMEBUFFER, r->framebuffer_);
  glGenRenderbuffers(1, &r->colour_);
  glBindRenderbuffer(GL_RENDERBUFFER, r->colour_);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, size.width, size.height);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, r->colour_);
  glGenRenderbuffers(1, &r->depth_);
  glBindRenderbuffer(GL_RENDERBUFFER, r->depth_);
  // Stencil marks where the skin was drawn, so the parts under it show only through its cut-outs.
  glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH24_STENCIL8, size.width, size.height);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_STENCIL_ATTACHMENT, GL_RENDERBUFFER, r->depth_);
  if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
    return make_error(fmt::format("render: glCheckFramebufferStatus: a {}x{} framebuffer is incomplete", size.width, size.height));
  }
  if (auto s = gl_check("glFramebufferRenderbuffer"); !s) return s.error();
  glViewport(0, 0, size.width, size.height);
  auto scene = program(projecting(kSceneVertexBody), kSceneFragment, "scene");
  if (!scene) return scene.error();
  r->scene_program_ = *scene;
  auto overlay = program(kOverlayVertex, kOverlayFragment, "overlay");
  if (!overlay) return overlay.error();
  r->overlay_program_ = *overlay;
  auto image = program(kImageVertex, kImageFragment, "image");
  if (!image) return image.error();
  r->image_program_ = *image;
  auto content = program(projecting(kContentVertexBody), kContentFragment, "content");
  if (!content) return content.error();
  r->content_program_ = *content;
  glGenVertexArrays(1, &r->vertex_array_);
  glBindVertexArray(r->vertex_array_);
  glGenBuffers(1, &r->buffer_);
  glGenBuffers(1, &r->index_buffer_);
  glGenTextures(1, &r->texture_);
  if (auto s = gl_check("creating the renderer's buffers"); !s) return s.error();
  return r;
}

ProjectorRenderer::~ProjectorRenderer() {
  glDeleteTextures(1, &texture_);
  glDeleteBuffers(1, &buffer_);
  glDeleteBuffers(1, &index_buffer_);
  glDeleteVertexArrays(1, &vertex_array_);
  glDeleteProgram(scene_program_);
  glDeleteProgram(overlay_program_);
  glDeleteProgram(image_program_);
  glDeleteProgram(content_program_);
  release_content();
  glDeleteRenderbuffers(1, &colour_);
  glDeleteRenderbuffers(1, &depth_);
  glDeleteFramebuffers(1, &framebuffer_);
}

Status ProjectorRenderer::clear(const cv::Scalar& bgr) {
  glBindFramebuffer(GL_FRAMEBUFFER, framebuffer_);
  glViewport(0, 0, size_.width, size_.height);
  glClearColor(static_cast<float>(bgr[2] / 255), static_cast<float>(bgr[1] / 255), static_cast<float>(bgr[0] / 255), 1.0f);
  glClearStencil(0);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT | GL_STENCIL_BUFFER_BIT);
  return gl_check("glClear");
}

namespace {

// The scene program's uniforms for this projector.
void set_projector(GLuint p, const VirtualProjector& v) {
  Eigen::Matrix4f view = Eigen::Matrix4f::Identity();
  view.topLeftCorner<3, 3>() = v.projector_from_gfx3.rotation_matrix().cast<float>();
  view.topRightCorner<3, 1>() = v.projector_from_gfx3.translation.cast<float>();
  glUniformMatrix4fv(glGetUniformLocation(p, "u_view"), 1, GL_FALSE, view.data());  // column-major, as GL wants
  const auto& k = v.model.intrinsics();
  const auto& d = v.model.distortion();
  glUniform4f(glGetUniformLocation(p, "u_k"), static_cast<float>(k.fx), static_cast<float>(k.fy), static_cast<float>(k.cx),
              static_cast<float>(k.cy));
  glUniform4f(glGetUniformLocation(p, "u_lens"), static_cast<float>(d.k1), static_cast<float>(d.k2), static_cast<float>(d.p1),
              static_cast<float>(d.p2));
  glUniform1f(glGetUniformLocation(p, "u_k3"), static_cast<float>(d.k3));
  glUniform2f(glGetUniformLocation(p, "u_size"), static_cast<float>(v.model.size().width), static_cast<float>(v.model.size().height));
  glUniform2f(glGetUniformLocation(p, "u_depth"), static_cast<float>(v.near_mm), static_cast<float>(v.far_mm));
}

}  // namespace

Status ProjectorRenderer::draw_mesh(const TriangleMesh& mesh, const cv::Scalar& bgr) {
  if (mesh.positions.empty() || mesh.triangles.empty()) return {};
  const std::vector<Eigen::Vector3f> normals = mesh.normals.size() == mesh.positions.size() ? mesh.normals : vertex_normals(mesh.positions, mesh.triangles);
  std::vector<float> vertices;
  vertices.reserve(mesh.positions.size() * 6);
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    for (int k = 0; k < 3; ++k) vertices.push_back(mesh.positions[i][k]);
    for (int k = 0; k < 3; ++k) vertices.push_back(normals[i][k]);
  }
  glBindFramebuffer(GL_FRAMEBUFFER, framebuffer_);
  glUseProgram(scene_program_);
  set_projector(scene_program_, projector_);
  set_colour(scene_program_, bgr);
  glUniform1i(glGetUniformLocation(scene_program_, "u_mode"), 1);
  glBindVertexArray(vertex_array_);
  glBindBuffer(GL_ARRAY_BUFFER, buffer_);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(vertices.size() * sizeof(float)), vertices.data(), GL_STREAM_DRAW);
  const GLint position = glGetAttribLocation(scene_program_, "a_position"), normal = glGetAttribLocation(scene_program_, "a_normal");
  glEnableVertexAttribArray(static_cast<GLuint>(position));
  glVertexAttribPointer(static_cast<GLuint>(position), 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float), nullptr);
  glEnableVertexAttribArray(static_cast<GLuint>(normal));
  glVertexAttribPointer(static_cast<GLuint>(normal), 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float), reinterpret_cast<void*>(3 * sizeof(float)));
  glVertexAttrib1f(static_cast<GLuint>(glGetAttribLocation(scene_program_, "a_size")), 0);
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, index_buffer_);
  glBufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(mesh.triangles.size() * sizeof(Triangle)), mesh.triangles.data(), GL_STREAM_DRAW);
  glEnable(GL_DEPTH_TEST);
  glDrawElements(GL_TRIANGLES, static_cast<GLsizei>(mesh.triangles.size() * 3), GL_UNSIGNED_INT, nullptr);
  glDisable(GL_DEPTH_TEST);
  glDisableVertexAttribArray(static_cast<GLuint>(normal));
  return gl_check("glDrawElements(mesh)");
}

Status ProjectorRenderer::draw_points(const std::vector<Eigen::Vector3f>& gfx3, const std::vector<float>& diameters_px, float diameter_px,
                                      int mode, const cv::Scalar& bgr, float alpha) {
  if (gfx3.empty()) return {};
  glBindFramebuffer(GL_FRAMEBUFFER, framebuffer_);
  glUseProgram(scene_program_);
  set_projector(scene_program_, projector_);
  set_colour(scene_program_, bgr);
  glUniform1i(glGetUniformLocation(scene_program_, "u_mode"), mode);
  glUniform1f(glGetUniformLocation(scene_program_, "u_alpha"), alpha);
  glUniform1f(glGetUniformLocation(scene_program_, "u_point_size"), diameter_px);
  glBindVertexArray(vertex_array_);
  std::vector<float> vertices;
  vertices.reserve(gfx3.size() * 4);
  for (size_t i = 0; i < gfx3.size(); ++i) {
    vertices.insert(vertices.end(), {gfx3[i].x(), gfx3[i].y(), gfx3[i].z(), i < diameters_px.size() ? diameters_px[i] : 0.0f});
  }
  glBindBuffer(GL_ARRAY_BUFFER, buffer_);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(vertices.size() * sizeof(float)), vertices.data(), GL_STREAM_DRAW);
  const GLint position = glGetAttribLocation(scene_program_, "a_position"), normal = glGetAttribLocation(scene_program_, "a_normal"),
              size = glGetAttribLocation(scene_program_, "a_size");
  glEnableVertexAttribArray(static_cast<GLuint>(position));
  glVertexAttribPointer(static_cast<GLuint>(position), 3, GL_FLOAT, GL_FALSE, 4 * sizeof(float), nullptr);
  glEnableVertexAttribArray(static_cast<GLuint>(size));
  glVertexAttribPointer(static_cast<GLuint>(size), 1, GL_FLOAT, GL_FALSE, 4 * sizeof(float), reinterpret_cast<void*>(3 * sizeof(float)));
  glDisableVertexAttribArray(static_cast<GLuint>(normal));
  glVertexAttrib3f(static_cast<GLuint>(normal), 0, 0, -1);
  if (alpha < 1) {
    glEnable(GL_BLEND);
    glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
  }
  glDrawArrays(GL_POINTS, 0, static_cast<GLsizei>(gfx3.size()));
  glDisable(GL_BLEND);
  glDisableVertexAttribArray(static_cast<GLuint>(size));
  glVertexAttrib1f(static_cast<GLuint>(size), 0);
  return gl_check("glDrawArrays(points)");
}

Status ProjectorRenderer::draw_dots(const std::vector<Eigen::Vector3f>& gfx3, float diameter_px, const cv::Scalar& bgr) {
  return draw_points(gfx3, {}, diameter_px, 2, bgr, 1);
}

Status ProjectorRenderer::draw_marks(const std::vector<SurfaceMark>& marks, bool ring, const cv::Scalar& bgr, float alpha) {
  std::vector<Eigen::Vector3f> points;
  std::vector<float> diameters;
  float range[2] = {1, 64};
  glGetFloatv(GL_ALIASED_POINT_SIZE_RANGE, range);
  const double f = 0.5 * (projector_.model.intrinsics().fx + projector_.model.intrinsics().fy);
  for (const SurfaceMark& m : marks) {
    const double z = (projector_.projector_from_gfx3 * m.gfx3.cast<double>()).z();
    if (!(z > projector_.near_mm)) continue;
    points.push_back(m.gfx3);
    diameters.push_back(std::clamp(static_cast<float>(f * m.diameter_mm / z), 1.0f, range[1]));
  }
  return draw_points(points, diameters, 0, ring ? 3 : 2, bgr, alpha);
}

Status ProjectorRenderer::draw_overlay(const std::vector<float>& triangles_px, const cv::Scalar& bgr) {
  glBindFramebuffer(GL_FRAMEBUFFER, framebuffer_);
  glUseProgram(overlay_program_);
  glUniform2f(glGetUniformLocation(overlay_program_, "u_size"), static_cast<float>(size_.width), static_cast<float>(size_.height));
  set_colour(overlay_program_, bgr);
  glBindVertexArray(vertex_array_);
  glBindBuffer(GL_ARRAY_BUFFER, buffer_);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(triangles_px.size() * sizeof(float)), triangles_px.data(), GL_STREAM_DRAW);
  const GLint pixel = glGetAttribLocation(overlay_program_, "a_pixel");
  glEnableVertexAttribArray(static_cast<GLuint>(pixel));
  glVertexAttribPointer(static_cast<GLuint>(pixel), 2, GL_FLOAT, GL_FALSE, 2 * sizeof(float), nullptr);
  glDrawArrays(GL_TRIANGLES, 0, static_cast<GLsizei>(triangles_px.size() / 2));
  return gl_check("glDrawArrays(overlay)");
}

Status ProjectorRenderer::draw_target(const Eigen::Vector2d& pro2, const cv::Scalar& bgr) {
  // The same target as eval's: rings of radius 12, 24 and 36 px, a crosshair of 48 px.
  std::vector<float> t;
  for (double r : {12.0, 24.0, 36.0}) ring(t, pro2, r - 1.5, r + 1.5);
  rectangle(t, pro2.x() - 48, pro2.y() - 1.5, pro2.x() + 48, pro2.y() + 1.5);
  rectangle(t, pro2.x() - 1.5, pro2.y() - 48, pro2.x() + 1.5, pro2.y() + 48);
  return draw_overlay(t, bgr);
}

Status ProjectorRenderer::draw_image(const cv::Mat& image) {
  if (image.empty() || (image.type() != CV_8UC1 && image.type() != CV_8UC3)) {
    return make_error("render: draw_image needs an 8-bit grey or BGR image");
  }
  cv::Mat rgb;
  cv::cvtColor(image, rgb, image.type() == CV_8UC1 ? cv::COLOR_GRAY2RGB : cv::COLOR_BGR2RGB);
  glBindFramebuffer(GL_FRAMEBUFFER, framebuffer_);
  glActiveTexture(GL_TEXTURE0);
  glBindTexture(GL_TEXTURE_2D, texture_);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  glTexImage2D(GL_TEXTURE_2D, 0, GL_RGB8, rgb.cols, rgb.rows, 0, GL_RGB, GL_UNSIGNED_BYTE, rgb.data);
  const bool same_size = rgb.cols == size_.width && rgb.rows == size_.height;
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, same_size ? GL_NEAREST : GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, same_size ? GL_NEAREST : GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  glUseProgram(image_program_);
  glUniform1i(glGetUniformLocation(image_program_, "u_image"), 0);
  const float corners[] = {-1, -1, 1, -1, 1, 1, -1, -1, 1, 1, -1, 1};
  glBindVertexArray(vertex_array_);
  glBindBuffer(GL_ARRAY_BUFFER, buffer_);
  glBufferData(GL_ARRAY_BUFFER, sizeof corners, corners, GL_STREAM_DRAW);
  const GLint corner = glGetAttribLocation(image_program_, "a_corner");
  glEnableVertexAttribArray(static_cast<GLuint>(corner));
  glVertexAttribPointer(static_cast<GLuint>(corner), 2, GL_FLOAT, GL_FALSE, 2 * sizeof(float), nullptr);
  glDrawArrays(GL_TRIANGLES, 0, 6);
  return gl_check("glDrawArrays(image)");
}

Result<cv::Mat> ProjectorRenderer::read_back() {
  glBindFramebuffer(GL_FRAMEBUFFER, framebuffer_);
  cv::Mat rgba(size_.height, size_.width, CV_8UC4);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, size_.width, size_.height, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data);
  if (auto s = gl_check("glReadPixels"); !s) return s.error();
  cv::Mat flipped, bgr;
  cv::flip(rgba, flipped, 0);  // GL's row 0 is the bottom
  cv::cvtColor(flipped, bgr, cv::COLOR_RGBA2BGR);
  return bgr;
}

void ProjectorRenderer::release_content() {
  for (GpuPart& p : parts_) {
    glDeleteBuffers(1, &p.positions);
    glDeleteBuffers(1, &p.uvs);
    glDeleteBuffers(1, &p.indices);
    glDeleteTextures(1, &p.texture);
    glDeleteVertexArrays(1, &p.vertex_array);
  }
  parts_.clear();
}

Status ProjectorRenderer::set_content(const HeadContent& content) {
  if (auto s = validate_content(content); !s) return s;
  release_content();
  for (const ContentPart& part : content.parts) {
    const auto layer = part_layer(part.name);
    if (!layer) continue;
    GpuPart g;
    g.layer = *layer;
    g.source = part;
    for (const MorphTarget& m : part.morphs) {
      SparseMorph sparse{m.name, {}, {}};
      for (size_t i = 0; i < m.deltas.size(); ++i) {
        if (m.deltas[i].isZero()) continue;
        sparse.vertices.push_back(static_cast<uint32_t>(i));
        sparse.deltas.push_back(m.deltas[i]);
      }
      g.morphs.push_back(std::move(sparse));
    }
    glGenVertexArrays(1, &g.vertex_array);
    glBindVertexArray(g.vertex_array);
    const GLint position = glGetAttribLocation(content_program_, "a_position"), uv = glGetAttribLocation(content_program_, "a_uv");
    glGenBuffers(1, &g.positions);
    glBindBuffer(GL_ARRAY_BUFFER, g.positions);
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(part.positions.size() * sizeof(Eigen::Vector3f)), part.positions.data(), GL_DYNAMIC_DRAW);
    glEnableVertexAttribArray(static_cast<GLuint>(position));
    glVertexAttribPointer(static_cast<GLuint>(position), 3, GL_FLOAT, GL_FALSE, sizeof(Eigen::Vector3f), nullptr);
    glGenBuffers(1, &g.uvs);
    glBindBuffer(GL_ARRAY_BUFFER, g.uvs);
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(part.uvs.size() * sizeof(Eigen::Vector2f)), part.uvs.data(), GL_STATIC_DRAW);
    glEnableVertexAttribArray(static_cast<GLuint>(uv));
    glVertexAttribPointer(static_cast<GLuint>(uv), 2, GL_FLOAT, GL_FALSE, sizeof(Eigen::Vector2f), nullptr);
    glGenBuffers(1, &g.indices);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, g.indices);
    glBufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(part.triangles.size() * sizeof(Triangle)), part.triangles.data(), GL_STATIC_DRAW);
    g.index_count = static_cast<GLsizei>(part.triangles.size() * 3);
    glBindVertexArray(vertex_array_);  // the element buffer binding stays with g's vertex array
    if (!part.texture.empty()) {
      cv::Mat rgba;
      cv::cvtColor(part.texture, rgba, cv::COLOR_BGRA2RGBA);
      glGenTextures(1, &g.texture);
      glBindTexture(GL_TEXTURE_2D, g.texture);
      glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
      // glTF's texture coordinates put (0, 0) at the image's top-left, the first row uploaded.
      glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, rgba.cols, rgba.rows, 0, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data);
      glGenerateMipmap(GL_TEXTURE_2D);
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    }
    parts_.push_back(std::move(g));
    if (auto s = gl_check("uploading the content"); !s) {
      release_content();
      return make_error(fmt::format("{} (part \"{}\")", s.error().message, part.name));
    }
  }
  return {};
}

Status ProjectorRenderer::draw_content(const MorphWeights& weights, float gain) {
  if (parts_.empty()) return make_error("render: draw_content before set_content");
  glBindFramebuffer(GL_FRAMEBUFFER, framebuffer_);
  glUseProgram(content_program_);
  set_projector(content_program_, projector_);
  glUniform1f(glGetUniformLocation(content_program_, "u_gain"), gain);
  glUniform1i(glGetUniformLocation(content_program_, "u_texture"), 0);
  glActiveTexture(GL_TEXTURE0);
  glEnable(GL_DEPTH_TEST);
  glEnable(GL_STENCIL_TEST);
  // The skin first, marking the stencil; the eyes and mouth only where it was cut out; the
  // tongue over both.
  for (PartLayer layer : {PartLayer::skin, PartLayer::under_skin, PartLayer::over_skin}) {
    if (layer == PartLayer::skin) {
      glStencilFunc(GL_ALWAYS, 1, 0xff);
      glStencilOp(GL_KEEP, GL_KEEP, GL_REPLACE);
    } else if (layer == PartLayer::under_skin) {
      glStencilFunc(GL_EQUAL, 0, 0xff);
      glStencilOp(GL_KEEP, GL_KEEP, GL_KEEP);
    } else {
      glDisable(GL_STENCIL_TEST);
      glDisable(GL_DEPTH_TEST);
    }
    for (GpuPart& p : parts_) {
      if (p.layer != layer) continue;
      std::vector<Eigen::Vector3f> positions = p.source.positions;
      for (const SparseMorph& m : p.morphs) {
        const auto w = weights.find(m.name);
        if (w == weights.end() || w->second == 0.0f || !std::isfinite(w->second)) continue;
        for (size_t k = 0; k < m.vertices.size(); ++k) positions[m.vertices[k]] += w->second * m.deltas[k];
      }
      glBindVertexArray(p.vertex_array);
      glBindBuffer(GL_ARRAY_BUFFER, p.positions);
      glBufferSubData(GL_ARRAY_BUFFER, 0, static_cast<GLsizeiptr>(positions.size() * sizeof(Eigen::Vector3f)), positions.data());
      glUniform1i(glGetUniformLocation(content_program_, "u_textured"), p.texture != 0 ? 1 : 0);
      const cv::Scalar& c = p.source.colour;
      glUniform4f(glGetUniformLocation(content_program_, "u_colour"), static_cast<float>(c[2] / 255), static_cast<float>(c[1] / 255),
                  static_cast<float>(c[0] / 255), 1.0f);
      glBindTexture(GL_TEXTURE_2D, p.texture);
      glDrawElements(GL_TRIANGLES, p.index_count, GL_UNSIGNED_INT, nullptr);
    }
  }
  glDisable(GL_STENCIL_TEST);
  glDisable(GL_DEPTH_TEST);
  glBindVertexArray(vertex_array_);
  return gl_check("glDrawElements(content)");
}

Status ProjectorRenderer::blit_to_default_framebuffer() {
  glBindFramebuffer(GL_READ_FRAMEBUFFER, framebuffer_);
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, 0);
  glBlitFramebuffer(0, 0, size_.width, size_.height, 0, 0, size_.width, size_.height, GL_COLOR_BUFFER_BIT, GL_NEAREST);
  glBindFramebuffer(GL_FRAMEBUFFER, framebuffer_);
  return gl_check("glBlitFramebuffer(to the output)");
}

}  // namespace touchshell::render
