// The simulated rig's image formation: what each camera pixel sees (built once), and each
// frame: the projector's light, the IR lights, the actors and the jig, through the lens
// blur, vignetting, exposure, gain and noise (docs/simulator.md).
#include "rig_impl.h"

namespace touchshell::sim::detail {

void RigImpl::build_camera_view(CameraView& view) const {
  const ImageSize size = view.truth.model.size();
  const int w = size.width, h = size.height;
  const Rigid3d rig_from_camera = view.truth.camera_from_rig.inverse();
  const Eigen::Vector3d center = rig_from_camera.translation;
  view.map_u = cv::Mat(h, w, CV_32F, cv::Scalar(kNoPixel));
  view.map_v = cv::Mat(h, w, CV_32F, cv::Scalar(kNoPixel));
  view.visible_gain = cv::Mat(h, w, CV_32F, cv::Scalar(0));
  view.points = cv::Mat(h, w, CV_32FC3, cv::Scalar::all(std::numeric_limits<float>::quiet_NaN()));
  view.vignetting = cv::Mat(h, w, CV_32F);
  for (size_t l = 0; l < illuminators_.size(); ++l) view.ir_background.emplace_back(h, w, CV_32F, cv::Scalar(0));

  // Pixel corners, for the jig's supersampling; pixel centres for the rays.
  view.corner_normalized = cv::Mat(h + 1, w + 1, CV_32FC2);
  for (int y = 0; y <= h; ++y) {
    for (int x = 0; x <= w; ++x) {
      auto n = view.truth.model.normalized_from_pixel({x - 0.5, y - 0.5});
      view.corner_normalized.at<cv::Vec2f>(y, x) =
          n ? cv::Vec2f(static_cast<float>(n->x()), static_cast<float>(n->y())) : cv::Vec2f(0, 0);
    }
  }
  const auto& k = view.truth.model.intrinsics();
  const double corner_r2 = std::pow(std::max(k.cx, w - 1 - k.cx), 2) + std::pow(std::max(k.cy, h - 1 - k.cy), 2);
  std::vector<Ray> rays(static_cast<size_t>(w) * h);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const double r2 = (std::pow(x - k.cx, 2) + std::pow(y - k.cy, 2)) / corner_r2;
      view.vignetting.at<float>(y, x) = static_cast<float>(1.0 - view.config.vignetting * r2);
      auto ray = view.truth.model.unproject({x, y});
      Ray& r = rays[static_cast<size_t>(y) * w + x];
      r.origin = center.cast<float>();
      r.direction = ray ? Eigen::Vector3f((rig_from_camera.rotation * *ray).cast<float>()) : Eigen::Vector3f::UnitZ();
      if (!ray) r.t_max = 0;
    }
  }
  std::vector<RayHit> hits(rays.size());
  caster_->cast(rays, hits, {.threads = 0, .coherent = true});

  // Where the projector's light lands for each pixel, and whether the shell shadows it.
  std::vector<Ray> to_projector(rays.size());
  std::vector<Eigen::Vector3d> lit(rays.size(), Eigen::Vector3d::Constant(std::nan("")));
  std::vector<Eigen::Vector3d> lit_normal(rays.size(), Eigen::Vector3d::Zero());
  for (size_t i = 0; i < rays.size(); ++i) {
    const Eigen::Vector3d dir = rays[i].direction.cast<double>();
    if (hits[i].hit) {
      lit[i] = center + hits[i].distance * dir;
      lit_normal[i] = hits[i].normal.cast<double>();
      view.points.at<cv::Vec3f>(static_cast<int>(i) / w, static_cast<int>(i) % w) =
          cv::Vec3f(static_cast<float>(lit[i].x()), static_cast<float>(lit[i].y()), static_cast<float>(lit[i].z()));
    } else if (rays[i].t_max > 0 && dir.z() > 1e-6) {
      lit[i] = center + (wall_z_ - center.z()) / dir.z() * dir;  // the background wall
      lit_normal[i] = -Eigen::Vector3d::UnitZ();
    }
    const Eigen::Vector3d v = lit[i] - projector_center_rig_;
    to_projector[i] = Ray{projector_center_rig_.cast<float>(), v.normalized().cast<float>()};
    // Slightly short of the point, so that the point's own triangle does not shadow it.
    to_projector[i].t_max = std::isfinite(v.norm()) ? static_cast<float>(v.norm() - 0.5) : 0.0f;
  }
  std::vector<RayHit> blocked(rays.size());
  caster_->cast(to_projector, blocked, {.threads = 0, .coherent = false});

  for (size_t i = 0; i < rays.size(); ++i) {
    const int y = static_cast<int>(i) / w, x = static_cast<int>(i) % w;
    if (!lit[i].allFinite()) continue;
    const float vignetting = view.vignetting.at<float>(y, x);
    if (hits[i].hit) {
      for (size_t l = 0; l < illuminators_.size(); ++l) {
        view.ir_background[l].at<float>(y, x) =
            static_cast<float>(kIrBackgroundDn * ir_irradiance(illuminators_[l], lit[i], lit_normal[i])) * vignetting;
      }
    }
    if (blocked[i].hit) continue;  // shadowed from the projector
    auto uv = projector_truth_.model.project(projector_truth_.projector_from_rig * lit[i]);
    if (!uv) continue;
    const Eigen::Vector3d v = lit[i] - projector_center_rig_;
    const double d = v.norm();
    const double cosine = std::abs(lit_normal[i].dot(v / d));
    const double albedo = hits[i].hit ? 1.0 : sim_.material.background_albedo;
    view.map_u.at<float>(y, x) = static_cast<float>(uv->x());
    view.map_v.at<float>(y, x) = static_cast<float>(uv->y());
    view.visible_gain.at<float>(y, x) = static_cast<float>(
        kVisibleWhiteDn * albedo * cosine * std::pow(kProjectorReferenceMm / d, 2)) * vignetting;
  }
  // Stored through the camera's lens blur (see render()).
  for (auto& background : view.ir_background) cv::GaussianBlur(background, background, cv::Size(0, 0), kCameraBlurPx);
}

void RigImpl::add_actor(const CameraView& view, const ActorState& state, const std::vector<bool>& on,
                        cv::Mat& signal) const {
  double irradiance = 0;
  for (size_t l = 0; l < illuminators_.size(); ++l) {
    if (on[l]) irradiance += ir_irradiance(illuminators_[l], state.contact, state.normal);
  }
  if (irradiance <= 0) return;
  const ActorOptics optics = optics_of(state.kind, state.glove);
  const Eigen::Vector3d in_camera = view.truth.camera_from_rig * state.contact;
  const double scatter2 = std::pow(sim_.material.scatter_mm, 2);
  const double spread2 = std::pow(optics.sigma0_mm, 2) + std::pow(kSpreadPerMm * state.height, 2);
  // The camera's lens blur, as millimetres on the shell at this distance: the spot is added
  // already blurred, so that IR frames need no per-frame blur (render()).
  const double lens2 = std::pow(kCameraBlurPx * in_camera.z() / view.truth.model.intrinsics().fx, 2);
  const double sigma2 = spread2 + scatter2 + lens2;
  const double flux_ratio = (std::pow(optics.sigma0_mm, 2) + scatter2 + lens2) / sigma2;
  const double coupling = 1 + kCouplingGain * std::exp(-state.height / kCouplingMm);
  const double transmit2 = std::pow(sim_.material.transmittance, 2) / std::pow(0.6, 2);
  // A contact spot's peak, before the lens blur, is kContactDn (times lighting and albedo).
  const double lens_peak = (std::pow(optics.sigma0_mm, 2) + scatter2) / (std::pow(optics.sigma0_mm, 2) + scatter2 + lens2);
  const double amplitude = kContactDn / (1 + kCouplingGain) * irradiance * optics.albedo *
                           coupling * flux_ratio * lens_peak * transmit2;

  auto centre = view.truth.model.project(in_camera);
  if (!centre) return;
  const double radius_px = 3.5 * std::sqrt(sigma2) * view.truth.model.intrinsics().fx / in_camera.z() + 3;
  const int x0 = std::max(0, static_cast<int>(centre->x() - radius_px));
  const int x1 = std::min(signal.cols - 1, static_cast<int>(centre->x() + radius_px));
  const int y0 = std::max(0, static_cast<int>(centre->y() - radius_px));
  const int y1 = std::min(signal.rows - 1, static_cast<int>(centre->y() + radius_px));
  const float inv_two_sigma2 = static_cast<float>(0.5 / sigma2);
  const cv::Vec3f c(static_cast<float>(state.contact.x()), static_cast<float>(state.contact.y()),
                    static_cast<float>(state.contact.z()));
  for (int y = y0; y <= y1; ++y) {
    const cv::Vec3f* points = view.points.ptr<cv::Vec3f>(y);
    const float* vignetting = view.vignetting.ptr<float>(y);
    float* out = signal.ptr<float>(y);
    for (int x = x0; x <= x1; ++x) {
      const cv::Vec3f d = points[x] - c;
      const float d2 = d.dot(d);
      if (!(d2 < 30 * sigma2)) continue;  // also skips NaN: no shell there
      out[x] += static_cast<float>(amplitude) * std::exp(-d2 * inv_two_sigma2) * vignetting[x];
    }
  }
}

void RigImpl::render_jig(const CameraView& view, const Rigid3d& rig_from_board, cv::Mat& signal) const {
  const Rigid3d board_from_rig = rig_from_board.inverse();
  const Rigid3d board_from_camera = board_from_rig * view.truth.camera_from_rig.inverse();
  const Eigen::Matrix3f r = board_from_camera.rotation_matrix().cast<float>();
  const Eigen::Vector3f o = board_from_camera.translation.cast<float>();
  constexpr int kSub = 4;  // 4 x 4 samples per pixel: anti-aliased edges for sub-pixel corners
  for (int y = 0; y < signal.rows; ++y) {
    float* out = signal.ptr<float>(y);
    const float* vignetting = view.vignetting.ptr<float>(y);
    for (int x = 0; x < signal.cols; ++x) {
      const cv::Vec2f c00 = view.corner_normalized.at<cv::Vec2f>(y, x);
      const cv::Vec2f c10 = view.corner_normalized.at<cv::Vec2f>(y, x + 1);
      const cv::Vec2f c01 = view.corner_normalized.at<cv::Vec2f>(y + 1, x);
      const cv::Vec2f c11 = view.corner_normalized.at<cv::Vec2f>(y + 1, x + 1);
      float sum = 0;
      for (int sy = 0; sy < kSub; ++sy) {
        const float fy = (static_cast<float>(sy) + 0.5f) / kSub;
        for (int sx = 0; sx < kSub; ++sx) {
          const float fx = (static_cast<float>(sx) + 0.5f) / kSub;
          const cv::Vec2f n = (1 - fy) * ((1 - fx) * c00 + fx * c10) + fy * ((1 - fx) * c01 + fx * c11);
          const Eigen::Vector3f d = r * Eigen::Vector3f(n[0], n[1], 1.0f);
          float value = 0.08f;  // the dark bench behind the board
          if (d.z() * o.z() < 0) {
            const float t = -o.z() / d.z();
            const float print = printed_board_->reflectance(o.x() + t * d.x(), o.y() + t * d.y());
            if (print >= 0) value = print;
          }
          sum += value;
        }
      }
      out[x] = kJigWhiteDn * sum / (kSub * kSub) * vignetting[x];
    }
  }
}

cv::Mat RigImpl::render(size_t index, Nanoseconds t, uint64_t sequence) const {
  const CameraView& view = views_.at(index);
  // Each capture thread draws into its own buffer, kept from frame to frame: a frame set
  // otherwise allocated and freed a few MB, for malloc to fragment or give back and take again.
  thread_local cv::Mat signal_buffer;
  signal_buffer.create(view.map_u.size(), CV_32F);
  cv::Mat& signal = signal_buffer;
  std::vector<ActorState> actors;
  std::optional<Rigid3d> rig_from_board;
  {
    std::lock_guard lock(mutex_);
    if (jig_view_) rig_from_board = jig_.rig_from_board[static_cast<size_t>(*jig_view_)];
    if (jig_script_start_) rig_from_board = jig_script_->at(t - *jig_script_start_).rig_from_board;
    for (const auto& a : actors_) {
      if (auto state = state_of(a, t)) actors.push_back(*state);
    }
  }
  // The camera's lens blur: applied here to the checkerboard and the projected light; the IR
  // background maps are stored blurred and the IR spots are added blurred, so that IR frames
  // (training, real time) skip this pass. Light leaking through the IR-pass filter (2 %) is
  // left unblurred for the same reason.
  if (rig_from_board) {
    render_jig(view, *rig_from_board, signal);  // every pixel
    cv::GaussianBlur(signal, signal, cv::Size(0, 0), kCameraBlurPx);
  } else {
    if (const std::shared_ptr<const cv::Mat> light = projected_light(t)) {
      cv::remap(*light, signal, view.map_u, view.map_v, cv::INTER_LINEAR, cv::BORDER_CONSTANT, 0);
      const bool filtered = filter_in(index);
      cv::multiply(signal, view.visible_gain, signal, filtered ? kVisibleLeak : 1.0);
      if (!filtered) cv::GaussianBlur(signal, signal, cv::Size(0, 0), kCameraBlurPx);
    } else {
      signal.setTo(0);
    }
    const std::vector<bool> on = lights_on();
    for (size_t l = 0; l < on.size(); ++l) {
      if (on[l]) signal += view.ir_background[l];
    }
    for (const auto& a : actors) add_actor(view, a, on, signal);
  }
  const double exposure = controls_[index].exposure_ms.load() / kReferenceExposureMs * controls_[index].gain.load();
  if (exposure != 1.0) signal *= exposure;

  // Read and shot noise from a generator seeded by (seed, camera, sequence): frames differ
  // from each other and repeat exactly for the same seed. xorshift64* gives four 16-bit
  // quantile indices per step.
  uint64_t state = splitmix64(sim_.seed ^ splitmix64(index * 0x1000193ull + sequence)) | 1;
  uint64_t bits = 0;
  int left = 0;
  cv::Mat image(signal.size(), CV_8UC1);
  const float max_index = static_cast<float>(sigma_lut_.size() - 1);
  for (int y = 0; y < signal.rows; ++y) {
    const float* in = signal.ptr<float>(y);
    uint8_t* out = image.ptr<uint8_t>(y);
    for (int x = 0; x < signal.cols; ++x) {
      if (left == 0) {
        state ^= state >> 12;
        state ^= state << 25;
        state ^= state >> 27;
        bits = state * 0x2545F4914F6CDD1Dull;
        left = 4;
      }
      const float z = normal_quantiles_[bits & 0xFFFF];
      bits >>= 16;
      --left;
      const float s = std::max(in[x], 0.0f);
      const float sigma = sigma_lut_[static_cast<size_t>(std::min(s * 4.0f, max_index))];
      out[x] = static_cast<uint8_t>(std::clamp(std::lrint(s + sigma * z), 0l, 255l));
    }
  }
  return image;
}

}  // namespace touchshell::sim::detail
