#include "touchshell/render/scene.h"

#include <fmt/format.h>

#include <cmath>
#include <memory>
#include <opencv2/imgproc.hpp>
#include <sstream>

namespace touchshell::render {

const char* to_string(Screen screen) {
  switch (screen) {
    case Screen::face: return "face";
    case Screen::image: return "image";
    case Screen::target: return "target";
    case Screen::calibration_needed: return "calibration_needed";
  }
  return "?";
}

namespace {

// Words of `text` in lines no wider than `width` pixels.
std::vector<std::string> wrap(const std::string& text, double scale, int thickness, int width) {
  std::vector<std::string> lines;
  std::string line, word;
  const auto fits = [&](const std::string& s) { return cv::getTextSize(s, cv::FONT_HERSHEY_SIMPLEX, scale, thickness, nullptr).width <= width; };
  std::istringstream words(text);
  while (words >> word) {
    const std::string next = line.empty() ? word : line + " " + word;
    if (!line.empty() && !fits(next)) {
      lines.push_back(line);
      line = word;
    } else {
      line = next;
    }
  }
  if (!line.empty()) lines.push_back(line);
  return lines;
}

}  // namespace

cv::Mat calibration_needed_picture(ImageSize size, const std::string& reason, const std::string& footer) {
  return status_picture(size, "Calibration needed", reason, "Hold the recalibrate button for 2 s, or start a calibration on the panel.", footer);
}

cv::Mat status_picture(ImageSize size, const std::string& headline, const std::string& detail, const std::string& hint, const std::string& footer) {
  cv::Mat picture(size.height, size.width, CV_8UC3, cv::Scalar(40, 28, 20));
  const double unit = size.height / 1080.0;
  const auto centred = [&](const std::string& text, double y, double scale, int thickness, const cv::Scalar& colour) {
    const cv::Size t = cv::getTextSize(text, cv::FONT_HERSHEY_SIMPLEX, scale, thickness, nullptr);
    cv::putText(picture, text, cv::Point((size.width - t.width) / 2, static_cast<int>(y)), cv::FONT_HERSHEY_SIMPLEX, scale, colour, thickness, cv::LINE_AA);
  };
  centred(headline, 0.36 * size.height, 2.6 * unit, std::max(1, static_cast<int>(5 * unit)), cv::Scalar(110, 200, 250));
  double y = 0.46 * size.height;
  for (const std::string& line : wrap(detail, 1.2 * unit, std::max(1, static_cast<int>(2 * unit)), static_cast<int>(0.7 * size.width))) {
    centred(line, y, 1.2 * unit, std::max(1, static_cast<int>(2 * unit)), cv::Scalar(230, 230, 230));
    y += 52 * unit;
  }
  centred(hint, y + 40 * unit, 0.9 * unit,
          std::max(1, static_cast<int>(2 * unit)), cv::Scalar(180, 180, 180));
  if (!footer.empty()) {
    double fy = 0.9 * size.height;
    for (const std::string& line : wrap(footer, 0.8 * unit, std::max(1, static_cast<int>(unit)), static_cast<int>(0.9 * size.width))) {
      centred(line, fy, 0.8 * unit, std::max(1, static_cast<int>(unit)), cv::Scalar(170, 170, 170));
      fy += 36 * unit;
    }
  }
  return picture;
}

Status draw_scene(ProjectorRenderer& r, const SceneState& state) {
  if (auto s = r.clear(); !s) return s;
  switch (state.screen) {
    case Screen::image:
      if (state.image.empty()) return make_error("render: the image screen has no image");
      return r.draw_image(state.image);
    case Screen::target:
      return r.draw_target(state.target_pro2, cv::Scalar(255, 255, 255));
    case Screen::calibration_needed:
      return r.draw_image(calibration_needed_picture(r.size(), state.reason, state.footer));
    case Screen::face:
      break;
  }
  if (auto s = r.draw_content(state.weights); !s) return s;
  std::vector<ProjectorRenderer::SurfaceMark> discs, rings;
  for (const TouchMark& t : state.touches) {
    discs.push_back({t.gfx3, t.diameter_mm});
    // One ring a second grows from the finger's edge, fading as it goes.
    const double phase = std::fmod(std::max(0.0, t.seconds_down), 1.0);
    rings.push_back({t.gfx3, static_cast<float>(t.diameter_mm + 36 * phase)});
  }
  if (state.touch_mask) {
    if (auto s = r.draw_marks(discs, false, cv::Scalar(210, 190, 40), 0.55f); !s) return s;
  }
  if (state.ripple && !state.touches.empty()) {
    // A ring's alpha follows its own phase; rings are grouped by none, so draw them one by one.
    for (size_t k = 0; k < rings.size(); ++k) {
      const double phase = std::fmod(std::max(0.0, state.touches[k].seconds_down), 1.0);
      if (auto s = r.draw_marks({rings[k]}, true, cv::Scalar(255, 255, 255), static_cast<float>(0.35 * (1 - phase))); !s) return s;
    }
  }
  return {};
}

DrawStep scene_draw_step(const Latest<SceneState>& latest, std::string startup) {
  // The calibration-needed picture is made once per reason, not per frame.
  auto cached_reason = std::make_shared<std::string>();
  auto cached = std::make_shared<cv::Mat>();
  return [&latest, startup = std::move(startup), cached_reason, cached](ProjectorRenderer& r, const FrameInfo&) -> Status {
    const std::shared_ptr<const SceneState> state = latest.get();
    const Screen screen = state ? state->screen : Screen::calibration_needed;
    if (screen != Screen::calibration_needed) return draw_scene(r, *state);
    const std::string& reason = state ? state->reason : startup;
    if (cached->empty() || *cached_reason != reason) {
      *cached = calibration_needed_picture(r.size(), reason);
      *cached_reason = reason;
    }
    if (auto s = r.clear(); !s) return s;
    return r.draw_image(*cached);
  };
}

}  // namespace touchshell::render
