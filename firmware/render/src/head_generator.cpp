#include "touchshell/render/head_generator.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <numbers>
#include <opencv2/imgproc.hpp>

namespace touchshell::render {
namespace {

constexpr double kPi = std::numbers::pi;

double gauss(double dx, double dy, double sx, double sy) { return std::exp(-0.5 * ((dx / sx) * (dx / sx) + (dy / sy) * (dy / sy))); }
double clamp01(double v) { return std::clamp(v, 0.0, 1.0); }
double smoothstep(double e0, double e1, double v) {
  const double t = clamp01((v - e0) / (e1 - e0));
  return t * t * (3 - 2 * t);
}
// 1 at 0, falling like a raised cosine to 0 at |x| = w.
double cosfall(double x, double w) { return std::abs(x) < w ? 0.5 * (1 + std::cos(kPi * x / w)) : 0.0; }

const FaceLayout kLayout;

// The face's surface: an ellipsoid about the head's centre (the content frame's origin) with
// the features added along the ray, parametrised by face coordinates.
struct FaceSurface {
  static Eigen::Vector3d direction(double x, double y) {
    const double theta = x / 85.0, phi = y / 100.0;  // about the arc length on a head this size
    return {std::sin(theta) * std::cos(phi), std::sin(phi), std::cos(theta) * std::cos(phi)};
  }
  static double features(double x, double y) {
    double f = 0;
    for (double s : {1.0, -1.0}) {
      f += -5 * gauss(x - s * kLayout.eye_x, y, 14, 9);  // eye sockets
      f += 3 * gauss(x - s * 30, y - 14, 20, 5);         // brow ridges
      f += 4 * gauss(x - s * 44, y + 36, 15, 15);        // cheeks
      f += 5 * gauss(x - s * 13, y + 46, 5, 5);          // the nose's wings
    }
    // The nose: a ridge from the bridge to the tip, then down to the upper lip.
    double height = 0, sigma = 6;
    if (y > -2) {
      height = 6 * std::exp(-((y + 2) / 8) * ((y + 2) / 8));
    } else if (y >= kLayout.nose_tip_y) {
      const double t = (-2 - y) / (-2 - kLayout.nose_tip_y);
      height = 6 + 16 * t * t;
      sigma = 6 + 5 * t;
    } else {
      height = 22 * std::exp(-((y - kLayout.nose_tip_y) / 5) * ((y - kLayout.nose_tip_y) / 5));
      sigma = 11;
    }
    f += height * std::exp(-0.5 * (x / sigma) * (x / sigma));
    const double ym = kLayout.mouth_y;
    f += 6 * gauss(x, y - ym, 30, 16) + 3.5 * gauss(x, y - ym - 6, 20, 4) + 4 * gauss(x, y - ym + 7, 19, 4.5);  // muzzle, lips
    f += 5 * gauss(x, y - ym + 30, 17, 10);                                                                    // chin
    return f;
  }
  static Eigen::Vector3f point(double x, double y, double extra_mm = 0) {
    const Eigen::Vector3d d = direction(x, y);
    const double a = 76, b = 112, c = 96;
    const double r = 1 / std::sqrt((d.x() / a) * (d.x() / a) + (d.y() / b) * (d.y() / b) + (d.z() / c) * (d.z() / c));
    return ((r + features(x, y) + extra_mm) * d).cast<float>();
  }
};

// Half-height of the mouth's cut-out (closed lips are a slit of this half-height in the
// texture, pulled shut in the geometry) and of an eye's opening, at x.
double mouth_slit(double x) {
  const double w = kLayout.mouth_half_width;
  return std::abs(x) < w ? 2.0 * std::sqrt(1 - (x / w) * (x / w)) : 0.0;
}
double eye_opening(double ex) { return std::abs(ex) < 1 ? kLayout.eye_half_height * std::sqrt(1 - ex * ex) : 0.0; }

constexpr double kSlitMargin = 3;  // mm either side of the slit over which the lips are stretched shut

// The geometry's y for a skin point: the mouth's slit is closed by pulling the rows within
// kSlitMargin of it onto the lip line.
double closed_mouth_y(double x, double y) {
  const double hs = mouth_slit(x), d = y - kLayout.mouth_y;
  if (hs <= 0 || std::abs(d) >= hs + kSlitMargin) return y;
  return kLayout.mouth_y + std::copysign(std::max(0.0, std::abs(d) - hs) * (hs + kSlitMargin) / kSlitMargin, d);
}

struct Slide {
  double dx = 0, dy = 0;
};

// Where a skin point slides, in face coordinates. (x, y): the point's texture position;
// gy: its geometric y (after the mouth is closed). Left-side shapes are written for the
// patient's left (+x); the right ones mirror them.
using SkinShape = std::function<Slide(double x, double y, double gy)>;

// How much of the jaw's drop a point below the lips takes: along the lips only the mouth's
// lens-shaped opening, further down the whole chin, fading out at the skin's lower edge.
double jaw_share(double x, double depth_below_lips, double gy) {
  const double w = kLayout.mouth_half_width;
  const double lens = std::abs(x) < w ? std::sqrt(1 - (x / w) * (x / w)) : 0.0;
  const double t = smoothstep(0, 25, depth_below_lips);
  return ((1 - t) * lens + t * cosfall(x, 75)) * smoothstep(kLayout.y_min, kLayout.y_min + 20, gy);
}

Slide upper_lid(double x, double y, double gy, double eye_x) {
  const double ex = (x - eye_x) / kLayout.eye_half_width, h = eye_opening(ex);
  if (h <= 0 || y < 0) return {};
  constexpr double kLid = 8;  // the lid's skin above the margin that folds down with it
  // Closed, the margin comes down a little past the lower one (2.15 h, not 2 h), so that no
  // sliver of the eye shows between the lids.
  if (gy <= h) return {0, -2.15 * h};
  if (gy < h + kLid) return {0, -2.15 * h * (1 - (gy - h) / kLid)};
  return {};
}
Slide lower_lid(double x, double y, double gy, double eye_x) {
  const double ex = (x - eye_x) / kLayout.eye_half_width, h = eye_opening(ex);
  if (h <= 0 || y >= 0) return {};
  constexpr double kLid = 6, kTravel = 1.4;
  if (gy >= -h) return {0, kTravel * h};
  if (gy > -h - kLid) return {0, kTravel * h * (1 - (-h - gy) / kLid)};
  return {};
}
Slide wide_lid(double x, double y, double gy, double eye_x) {
  const double ex = (x - eye_x) / kLayout.eye_half_width;
  if (y < 0) return {};
  const double lift = 2.5 * cosfall(ex, 1.25) * (1 - smoothstep(eye_opening(ex), eye_opening(ex) + 10, gy));
  return {0, lift};
}

std::vector<std::pair<std::string, SkinShape>> skin_shapes() {
  const double ym = kLayout.mouth_y, w = kLayout.mouth_half_width, ex = kLayout.eye_x;
  std::vector<std::pair<std::string, SkinShape>> shapes;
  auto both = [&](const std::string& name, std::function<Slide(double, double, double)> left) {
    shapes.emplace_back(name + "_L", left);
    shapes.emplace_back(name + "_R", [left](double x, double y, double gy) {
      const Slide s = left(-x, y, gy);
      return Slide{-s.dx, s.dy};
    });
  };
  const SkinShape lip_upper_up = [=](double x, double y, double gy) {
    if (y < ym) return Slide{};
    return Slide{0, 6 * cosfall(x, w + 3) * clamp01(1 - (gy - ym) / 18)};
  };
  const SkinShape lip_lower_down = [=](double x, double y, double gy) {
    if (y >= ym) return Slide{};
    return Slide{0, -6 * cosfall(x, w + 3) * clamp01(1 - (ym - gy) / 20)};
  };
  // The lips whole (a finger's drag moves both sides, weak or not) and each side's half
  // (speech, where a weak side moves less): the halves fade across the midline, so that
  // they add up to the whole along the face (on the curved skin, to within a millimetre)
  // and no crease shows between them.
  shapes.emplace_back("lip_upper_up", lip_upper_up);
  shapes.emplace_back("lip_lower_down", lip_lower_down);
  const auto left_half = [](SkinShape whole) {
    return [whole](double x, double y, double gy) {
      const Slide s = whole(x, y, gy);
      const double k = smoothstep(-4, 4, x);
      return Slide{k * s.dx, k * s.dy};
    };
  };
  both("lip_upper_up", left_half(lip_upper_up));
  both("lip_lower_down", left_half(lip_lower_down));
  shapes.emplace_back("jaw_open", [=](double x, double y, double gy) {
    if (y >= ym) return Slide{};
    return Slide{0, -12 * jaw_share(x, ym - gy, gy)};
  });
  both("lips_wide", left_half([=](double x, double, double gy) { return Slide{std::copysign(5 * gauss(std::abs(x) - w, gy - ym, 12, 10), x), 0}; }));
  both("lips_pucker", left_half([=](double x, double, double gy) { return Slide{-std::copysign(6 * gauss(std::abs(x) - w, gy - ym, 14, 10), x), 0}; }));
  both("cheek_puff", [=](double x, double, double gy) {
    // Air in the cheek: on a rigid shell the cheek's paint spreads out from its middle, up
    // to 5 mm at 18 mm from it, as if the skin were stretched.
    const double dx = x - 42, dy = gy + 42, r = std::hypot(dx, dy), s = r / 18;
    if (r < 1e-9) return Slide{};
    const double k = 5 * s * std::exp(0.5 - 0.5 * s * s) / r;
    return Slide{k * dx, k * dy};
  });
  both("smile", [=](double x, double, double gy) {
    const double corner = gauss(x - w, gy - ym, 13, 11), cheek = gauss(x - 40, gy + 40, 16, 14);
    return Slide{4 * corner, 5 * corner + 3 * cheek};
  });
  both("droop", [=](double x, double, double gy) {
    // A lower-face palsy: the mouth's corner and the cheek sag; the lips sag less toward the
    // midline; the forehead is spared.
    return Slide{-1.5 * gauss(x - w, gy - ym, 16, 12), -7 * gauss(x - w, gy - ym, 16, 12) - 4 * gauss(x - 42, gy + 45, 20, 20)};
  });
  both("eyelid_upper", [=](double x, double y, double gy) { return upper_lid(x, y, gy, ex); });
  both("eyelid_lower", [=](double x, double y, double gy) { return lower_lid(x, y, gy, ex); });
  both("eye_wide", [=](double x, double y, double gy) { return wide_lid(x, y, gy, ex); });
  both("brow_raise", [=](double x, double, double gy) { return Slide{0, 6 * gauss(x - 30, gy - 16, 20, 10) * smoothstep(4, 12, gy)}; });
  both("brow_lower", [=](double x, double, double gy) {
    const double k = gauss(x - 26, gy - 15, 16, 9) * smoothstep(5, 12, gy);
    return Slide{-3 * k, -3.5 * k};
  });
  shapes.emplace_back("nose_wrinkle", [](double x, double, double gy) {
    return Slide{0, 3 * (gauss(x - 12, gy + 44, 7, 7) + gauss(x + 12, gy + 44, 7, 7)) + 2 * gauss(x, gy + 15, 8, 10)};
  });
  return shapes;
}

struct Grid {
  std::vector<Eigen::Vector2d> face;  // face coordinates per vertex
  std::vector<Triangle> triangles;
  int columns = 0, rows = 0;
};

// A grid over [x0, x1] x [y0, y1]; triangles wind counter-clockwise seen from outside (+z).
Grid make_grid(double x0, double x1, double y0, double y1, double step) {
  Grid g;
  g.columns = static_cast<int>(std::lround((x1 - x0) / step)) + 1;
  g.rows = static_cast<int>(std::lround((y1 - y0) / step)) + 1;
  for (int j = 0; j < g.rows; ++j) {
    for (int i = 0; i < g.columns; ++i) {
      g.face.emplace_back(x0 + (x1 - x0) * i / (g.columns - 1), y0 + (y1 - y0) * j / (g.rows - 1));
    }
  }
  for (int j = 0; j + 1 < g.rows; ++j) {
    for (int i = 0; i + 1 < g.columns; ++i) {
      const auto v = [&](int a, int b) { return static_cast<uint32_t>(b * g.columns + a); };
      // x grows to the patient's left, which is the viewer's right seen from the front.
      g.triangles.push_back({v(i, j), v(i + 1, j), v(i, j + 1)});
      g.triangles.push_back({v(i + 1, j), v(i + 1, j + 1), v(i, j + 1)});
    }
  }
  return g;
}

// Texture pixel of a face point, for a texture covering [x0, x1] x [y0, y1] at `ppm`.
cv::Point2f to_pixel(double x, double y, double x0, double y1, double ppm) {
  return {static_cast<float>((x - x0) * ppm), static_cast<float>((y1 - y) * ppm)};
}

void blend(cv::Mat& bgra, const cv::Mat& mask, const cv::Scalar& bgr, double blur_px) {
  cv::Mat soft;
  mask.convertTo(soft, CV_32F, 1.0 / 255);
  if (blur_px > 0) cv::GaussianBlur(soft, soft, cv::Size(), blur_px);
  for (int r = 0; r < bgra.rows; ++r) {
    auto* p = bgra.ptr<cv::Vec4b>(r);
    const float* a = soft.ptr<float>(r);
    for (int c = 0; c < bgra.cols; ++c) {
      for (int k = 0; k < 3; ++k) p[c][k] = cv::saturate_cast<uchar>(p[c][k] * (1 - a[c]) + bgr[k] * a[c]);
    }
  }
}

cv::Mat paint_skin(const HeadGeneratorOptions& o) {
  const FaceLayout& L = kLayout;
  const double ppm = o.texture_px_per_mm;
  const int width = static_cast<int>(std::lround((L.x_max - L.x_min) * ppm)), height = static_cast<int>(std::lround((L.y_max - L.y_min) * ppm));
  cv::Mat skin(height, width, CV_8UC4, cv::Scalar(140, 172, 222, 255));
  // Mottling: faint low-frequency noise, +-3 levels.
  cv::RNG rng(o.seed);
  cv::Mat noise(height / 48 + 2, width / 48 + 2, CV_32F);
  rng.fill(noise, cv::RNG::UNIFORM, -3, 3);
  cv::resize(noise, noise, skin.size(), 0, 0, cv::INTER_CUBIC);
  for (int r = 0; r < height; ++r) {
    auto* p = skin.ptr<cv::Vec4b>(r);
    for (int c = 0; c < width; ++c) {
      for (int k = 0; k < 3; ++k) p[c][k] = cv::saturate_cast<uchar>(p[c][k] + noise.at<float>(r, c));
    }
  }
  const auto px = [&](double x, double y) { return to_pixel(x, y, L.x_min, L.y_max, ppm); };
  const auto mask = [&] { return cv::Mat(height, width, CV_8U, cv::Scalar(0)); };
  const auto fill = [&](cv::Mat& m, const std::vector<cv::Point2f>& poly) {
    std::vector<cv::Point> p;
    for (const auto& q : poly) p.emplace_back(cv::Point(static_cast<int>(std::lround(q.x * 16)), static_cast<int>(std::lround(q.y * 16))));
    cv::fillPoly(m, std::vector<std::vector<cv::Point>>{p}, cv::Scalar(255), cv::LINE_AA, 4);
  };
  // Cheeks' blush and the eye sockets' shade.
  {
    cv::Mat m = mask();
    for (double s : {1.0, -1.0}) cv::ellipse(m, px(s * 44, -36), cv::Size(static_cast<int>(16 * ppm), static_cast<int>(12 * ppm)), 0, 0, 360, cv::Scalar(90), -1);
    blend(skin, m, cv::Scalar(120, 140, 225), 8 * ppm);
    cv::Mat e = mask();
    for (double s : {1.0, -1.0}) cv::ellipse(e, px(s * L.eye_x, 1), cv::Size(static_cast<int>(18 * ppm), static_cast<int>(11 * ppm)), 0, 0, 360, cv::Scalar(70), -1);
    blend(skin, e, cv::Scalar(110, 130, 170), 4 * ppm);
  }
  // Lips, with a cupid's bow.
  {
    cv::Mat m = mask();
    const double w = L.mouth_half_width, ym = L.mouth_y;
    std::vector<cv::Point2f> upper, lower;
    for (int i = 0; i <= 64; ++i) {
      const double x = -w + 2 * w * i / 64, shape = std::pow(std::max(0.0, 1 - (x / w) * (x / w)), 0.6);
      upper.push_back(px(x, ym + mouth_slit(x) + 7.5 * shape * (1 - 0.3 * std::exp(-(x / 3.5) * (x / 3.5)))));
      lower.push_back(px(x, ym - mouth_slit(x) - 9.5 * shape));
    }
    std::vector<cv::Point2f> slit_top, slit_bottom;
    for (int i = 64; i >= 0; --i) {
      const double x = -w + 2 * w * i / 64;
      slit_top.push_back(px(x, ym));
      slit_bottom.push_back(px(x, ym));
    }
    upper.insert(upper.end(), slit_top.begin(), slit_top.end());
    lower.insert(lower.end(), slit_bottom.begin(), slit_bottom.end());
    fill(m, upper);
    fill(m, lower);
    blend(skin, m, cv::Scalar(100, 96, 188), 0.6 * ppm);
  }
  // Brows: tapering strokes.
  {
    cv::Mat m = mask();
    for (double s : {1.0, -1.0}) {
      for (int i = 0; i < 40; ++i) {
        const double t0 = i / 40.0, t1 = (i + 1) / 40.0;
        const auto at = [&](double t) { return px(s * (12 + 38 * t), 14 + 5 * std::sin(kPi * (0.15 + 0.85 * t)) - 2 * t); };
        const int thickness = std::max(1, static_cast<int>(std::lround((4.5 - 2.5 * t0) * ppm)));
        cv::line(m, at(t0), at(t1), cv::Scalar(255), thickness, cv::LINE_AA);
      }
    }
    blend(skin, m, cv::Scalar(45, 58, 82), 0.8 * ppm);
  }
  // Nostrils.
  {
    cv::Mat m = mask();
    for (double s : {1.0, -1.0}) {
      cv::ellipse(m, px(s * 6.5, -50), cv::Size(static_cast<int>(3.2 * ppm), static_cast<int>(1.8 * ppm)), s * 20, 0, 360, cv::Scalar(255), -1, cv::LINE_AA);
    }
    blend(skin, m, cv::Scalar(50, 55, 95), 0.8 * ppm);
  }
  // Lash lines above the eyes, then the cut-outs: the eyes' openings and the mouth's slit.
  {
    cv::Mat lash = mask(), hole = mask();
    for (double s : {1.0, -1.0}) {
      std::vector<cv::Point2f> top, bottom;
      for (int i = 0; i <= 48; ++i) {
        const double ex = -1 + 2.0 * i / 48, x = s * L.eye_x + ex * L.eye_half_width;
        top.push_back(px(x, eye_opening(ex)));
        bottom.push_back(px(x, -eye_opening(ex)));
      }
      std::vector<cv::Point> lash_line;
      for (const auto& p : top) lash_line.emplace_back(cv::Point(static_cast<int>(p.x), static_cast<int>(p.y)));
      cv::polylines(lash, lash_line, false, cv::Scalar(255), static_cast<int>(std::lround(1.4 * ppm)), cv::LINE_AA);
      std::reverse(bottom.begin(), bottom.end());
      top.insert(top.end(), bottom.begin(), bottom.end());
      fill(hole, top);
    }
    blend(skin, lash, cv::Scalar(40, 45, 60), 0.3 * ppm);
    std::vector<cv::Point2f> slit;
    const double w = L.mouth_half_width;
    for (int i = 0; i <= 64; ++i) slit.push_back(px(-w + 2 * w * i / 64, L.mouth_y + mouth_slit(-w + 2 * w * i / 64)));
    for (int i = 64; i >= 0; --i) slit.push_back(px(-w + 2 * w * i / 64, L.mouth_y - mouth_slit(-w + 2 * w * i / 64)));
    fill(hole, slit);
    for (int r = 0; r < height; ++r) {
      auto* p = skin.ptr<cv::Vec4b>(r);
      const uchar* h = hole.ptr<uchar>(r);
      for (int c = 0; c < width; ++c) p[c][3] = h[c] >= 128 ? 0 : 255;
    }
  }
  return skin;
}

// An eyeball's visible front: sclera, iris and pupil, centred in a 32 x 20 mm patch.
constexpr double kEyePatchX = 16, kEyePatchY = 10, kIris = 5.8, kPupil = 2.4, kPupilDilated = 4.0, kPupilConstricted = 0.8;

cv::Mat paint_eye() {
  constexpr double ppm = 8;
  const int width = static_cast<int>(2 * kEyePatchX * ppm), height = static_cast<int>(2 * kEyePatchY * ppm);
  cv::Mat eye(height, width, CV_8UC4, cv::Scalar(236, 238, 242, 255));
  const cv::Point2f c(width / 2.0f, height / 2.0f);
  for (int r = 0; r < height; ++r) {
    for (int col = 0; col < width; ++col) {
      const double dx = (col + 0.5 - c.x) / ppm, dy = (r + 0.5 - c.y) / ppm, d = std::hypot(dx, dy);
      cv::Vec4b& p = eye.at<cv::Vec4b>(r, col);
      if (d < kPupil) {
        p = {12, 12, 14, 255};
      } else if (d < kIris) {
        // Hazel: radial streaks, darker at the limbus.
        const double streak = 0.5 + 0.5 * std::sin(std::atan2(dy, dx) * 23), t = (d - kPupil) / (kIris - kPupil);
        const double k = (0.75 + 0.25 * streak) * (1 - 0.45 * t * t);
        p = {static_cast<uchar>(40 * k), static_cast<uchar>(90 * k), static_cast<uchar>(120 * k), 255};
      } else if (d < kIris + 0.5) {
        p = {35, 45, 55, 255};
      } else if (std::abs(dx) > 11) {
        p = {170, 175, 215, 255};  // the corners, pinker
      }
    }
  }
  return eye;
}

// The mouth's inside: teeth and gums above and below the lip line, dark behind.
constexpr double kMouthX = 32, kMouthAbove = 12, kMouthBelow = 24;

cv::Mat paint_mouth() {
  constexpr double ppm = 8;
  const double ym = kLayout.mouth_y, x0 = -kMouthX, y1 = ym + kMouthAbove;
  const int width = static_cast<int>(2 * kMouthX * ppm), height = static_cast<int>((kMouthAbove + kMouthBelow) * ppm);
  cv::Mat m(height, width, CV_8UC4, cv::Scalar(40, 38, 92, 255));
  const auto px = [&](double x, double y) { return to_pixel(x, y, x0, y1, ppm); };
  const auto box = [&](double xa, double ya, double xb, double yb, const cv::Scalar& bgr) {
    cv::rectangle(m, cv::Rect(px(xa, ya), px(xb, yb)), bgr, -1);
  };
  box(-24, ym + 11, 24, ym + 7, cv::Scalar(120, 115, 205, 255));  // upper gum
  box(-24, ym - 7, 24, ym - 11, cv::Scalar(120, 115, 205, 255));  // lower gum
  for (int i = -5; i < 5; ++i) {
    const double xa = i * 4.6 + 0.3, xb = (i + 1) * 4.6 - 0.3;
    box(xa, ym + 7.5, xb, ym + 0.6, cv::Scalar(222, 232, 238, 255));
    box(xa, ym - 0.6, xb, ym - 6.5, cv::Scalar(215, 226, 232, 255));
  }
  box(-kMouthX, ym + 0.4, kMouthX, ym - 0.4, cv::Scalar(20, 18, 40, 255));  // the gap between the teeth, stretched as the jaw drops
  return m;
}

constexpr double kTongueX = 17, kTongueY = 14;

cv::Mat paint_tongue() {
  constexpr double ppm = 8;
  const int width = static_cast<int>(2 * kTongueX * ppm), height = static_cast<int>(2 * kTongueY * ppm);
  cv::Mat t(height, width, CV_8UC4, cv::Scalar(0, 0, 0, 0));
  cv::ellipse(t, cv::Point(width / 2, height / 2), cv::Size(width / 2 - 2, height / 2 - 2), 0, 0, 360, cv::Scalar(105, 100, 205, 255), -1);
  cv::line(t, cv::Point(width / 2, 4), cv::Point(width / 2, height * 3 / 4), cv::Scalar(85, 80, 170, 255), static_cast<int>(ppm), cv::LINE_AA);
  return t;
}

// A part on a grid over face coordinates, its positions from `place`, its morph targets from
// `shapes` (a slide in face coordinates, back onto the surface).
ContentPart grid_part(const std::string& name, double x0, double x1, double y0, double y1, double step,
                      const std::function<Eigen::Vector2d(const Eigen::Vector2d&)>& rest,
                      const std::vector<std::pair<std::string, std::function<Eigen::Vector2d(const Eigen::Vector2d&, const Eigen::Vector2d&)>>>& shapes) {
  const Grid g = make_grid(x0, x1, y0, y1, step);
  ContentPart part;
  part.name = name;
  part.triangles = g.triangles;
  std::vector<Eigen::Vector2d> rest_face;
  for (const Eigen::Vector2d& f : g.face) {
    rest_face.push_back(rest(f));
    part.positions.push_back(FaceSurface::point(rest_face.back().x(), rest_face.back().y()));
    part.uvs.emplace_back(static_cast<float>((f.x() - x0) / (x1 - x0)), static_cast<float>((y1 - f.y()) / (y1 - y0)));
  }
  for (const auto& [morph, shape] : shapes) {
    MorphTarget t{morph, {}};
    t.deltas.reserve(g.face.size());
    for (size_t i = 0; i < g.face.size(); ++i) {
      const Eigen::Vector2d to = shape(g.face[i], rest_face[i]);
      t.deltas.push_back(to == rest_face[i] ? Eigen::Vector3f::Zero() : Eigen::Vector3f(FaceSurface::point(to.x(), to.y()) - part.positions[i]));
    }
    part.morphs.push_back(std::move(t));
  }
  return part;
}

}  // namespace

const FaceLayout& default_face_layout() { return kLayout; }

HeadContent generate_default_head(const HeadGeneratorOptions& o) {
  const FaceLayout& L = kLayout;
  HeadContent head;
  using Shape = std::function<Eigen::Vector2d(const Eigen::Vector2d&, const Eigen::Vector2d&)>;
  std::vector<std::pair<std::string, Shape>> skin;
  for (const auto& [name, shape] : skin_shapes()) {
    skin.emplace_back(name, [shape = shape](const Eigen::Vector2d& face, const Eigen::Vector2d& rest) {
      const Slide s = shape(face.x(), face.y(), rest.y());
      return Eigen::Vector2d(rest.x() + s.dx, rest.y() + s.dy);
    });
  }
  head.parts.push_back(grid_part(kSkinPart, L.x_min, L.x_max, L.y_min, L.y_max, o.grid_mm,
                                 [](const Eigen::Vector2d& f) { return Eigen::Vector2d(f.x(), closed_mouth_y(f.x(), f.y())); }, skin));
  head.parts.back().texture = paint_skin(o);

  const cv::Mat eye_texture = paint_eye();
  for (double side : {1.0, -1.0}) {
    const double cx = side * L.eye_x;
    const auto iris_share = [](const Eigen::Vector2d& local) { return 1 - smoothstep(kIris + 0.7, 15, std::hypot(local.x(), 1.3 * local.y())); };
    std::vector<std::pair<std::string, Shape>> eye;
    for (const auto& [name, move] : {std::pair{"gaze_left", Eigen::Vector2d(4.5, 0)}, {"gaze_right", Eigen::Vector2d(-4.5, 0)},
                                     {"gaze_up", Eigen::Vector2d(0, 3)}, {"gaze_down", Eigen::Vector2d(0, -3)}}) {
      eye.emplace_back(name, [=, move = move](const Eigen::Vector2d& f, const Eigen::Vector2d&) {
        return Eigen::Vector2d(f + move * iris_share(f - Eigen::Vector2d(cx, 0)));
      });
    }
    // Each eye's pupil on its own (a blown pupil, a pen light): its radius from 2.4 mm to
    // 4.0 (dilated) or 0.8 (constricted to a point), the iris stretched between it and its rim.
    const std::string eye_side = side > 0 ? "_L" : "_R";
    for (const auto& [name, radius] : {std::pair{"pupil_dilate", kPupilDilated}, std::pair{"pupil_constrict", kPupilConstricted}}) {
      eye.emplace_back(name + eye_side, [=, radius = radius](const Eigen::Vector2d& f, const Eigen::Vector2d&) {
        const Eigen::Vector2d local = f - Eigen::Vector2d(cx, 0);
        const double r = local.norm();
        if (r <= 1e-9 || r >= kIris) return f;
        const double to = r < kPupil ? r * radius / kPupil : radius + (r - kPupil) * (kIris - radius) / (kIris - kPupil);
        return Eigen::Vector2d(Eigen::Vector2d(cx, 0) + local * (to / r));
      });
    }
    head.parts.push_back(grid_part(side > 0 ? "eye_L" : "eye_R", cx - kEyePatchX, cx + kEyePatchX, -kEyePatchY, kEyePatchY, 0.5,
                                   [](const Eigen::Vector2d& f) { return f; }, eye));
    head.parts.back().texture = eye_texture;
  }

  const double ym = L.mouth_y;
  head.parts.push_back(grid_part("mouth", -kMouthX, kMouthX, ym - kMouthBelow, ym + kMouthAbove, 0.75, [](const Eigen::Vector2d& f) { return f; },
                                 {{"jaw_open", [=](const Eigen::Vector2d& f, const Eigen::Vector2d&) {
                                    if (f.y() >= ym) return f;
                                    return Eigen::Vector2d(f.x(), f.y() - 12 * jaw_share(f.x(), ym - f.y(), f.y()));
                                  }}}));
  head.parts.back().texture = paint_mouth();

  // The tongue rests shrunk to a point inside the closed mouth (nothing to draw) and comes
  // out over the lower lip.
  const Eigen::Vector2d tongue_root(0, ym - 3), tongue_out(0, ym - 13);
  head.parts.push_back(grid_part("tongue", -kTongueX, kTongueX, -kTongueY, kTongueY, 1.0, [=](const Eigen::Vector2d&) { return tongue_root; },
                                 {{"tongue_out", [=](const Eigen::Vector2d& f, const Eigen::Vector2d&) { return Eigen::Vector2d(tongue_out + f); }},
                                  // Put out, the tongue points to one side (a deviation): 2 mm at its root, 7 mm at the tip.
                                  {"tongue_left", [=](const Eigen::Vector2d& f, const Eigen::Vector2d&) {
                                     return Eigen::Vector2d(tongue_root + Eigen::Vector2d(2 + 5 * (kTongueY - f.y()) / (2 * kTongueY), 0));
                                   }},
                                  {"tongue_right", [=](const Eigen::Vector2d& f, const Eigen::Vector2d&) {
                                     return Eigen::Vector2d(tongue_root - Eigen::Vector2d(2 + 5 * (kTongueY - f.y()) / (2 * kTongueY), 0));
                                   }}}));
  head.parts.back().texture = paint_tongue();

  head.landmarks.centre = Eigen::Vector3f::Zero();
  head.landmarks.nose_tip = FaceSurface::point(0, L.nose_tip_y);
  // Where the painted face has them, in face coordinates: the eyes' openings end at eye_x
  // +- eye_half_width, the lips' slit at +- mouth_half_width; the lips, the chin and the nose's
  // base are the features' centres (FaceSurface::features).
  const std::pair<const char*, Eigen::Vector2d> face[] = {
      {"subnasale", {0, L.nose_tip_y - 9}},   {"upper_lip", {0, ym + 6}},
      {"stomion", {0, ym}},                   {"lower_lip", {0, ym - 7}},
      {"chin", {0, ym - 30}},                 {"mouth_corner_left", {L.mouth_half_width, ym}},
      {"mouth_corner_right", {-L.mouth_half_width, ym}},
      {"eye_inner_left", {L.eye_x - L.eye_half_width, 0}}, {"eye_inner_right", {-(L.eye_x - L.eye_half_width), 0}},
      {"eye_outer_left", {L.eye_x + L.eye_half_width, 0}}, {"eye_outer_right", {-(L.eye_x + L.eye_half_width), 0}}};
  for (const auto& [name, xy] : face) head.landmarks.face[name] = FaceSurface::point(xy.x(), xy.y());
  return head;
}

}  // namespace touchshell::render
