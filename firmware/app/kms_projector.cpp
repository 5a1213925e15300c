#include "touchshell/app/kms_projector.h"

#include <fmt/format.h>

#include <condition_variable>
#include <future>
#include <mutex>
#include <thread>

#include "touchshell/core/log.h"
#include "touchshell/render/kms_output.h"
#include "touchshell/render/projector_renderer.h"

namespace touchshell::app {
namespace {

spdlog::logger& logger() {
  static spdlog::logger& l = log::category("daemon");
  return l;
}

class KmsProjector final : public ProjectorOutput {
 public:
  explicit KmsProjector(ProjectorConfig config) : config_(std::move(config)) {}
  ~KmsProjector() override {
    {
      std::lock_guard lock(mutex_);
      stopping_ = true;
    }
    wake_.notify_all();
    if (thread_.joinable()) thread_.join();
  }

  Status open() {
    std::promise<Status> opened;
    auto result = opened.get_future();
    thread_ = std::thread([this, &opened] { run(opened); });
    Status s = result.get();
    if (!s) thread_.join();
    return s;
  }

  const std::string& name() const override { return config_.name; }
  ImageSize size() const override { return config_.resolution; }
  double refresh_hz() const override { return config_.refresh_hz; }
  Status show(const cv::Mat& image) override {
    if (image.cols != config_.resolution.width || image.rows != config_.resolution.height ||
        (image.type() != CV_8UC1 && image.type() != CV_8UC3)) {
      return make_error(fmt::format("projector {}: expected a {}x{} grey or BGR image, got {}x{}", config_.name, config_.resolution.width,
                                    config_.resolution.height, image.cols, image.rows));
    }
    std::string error;
    {
      std::lock_guard lock(mutex_);
      image.copyTo(pending_);
      has_pending_ = true;
      error.swap(last_error_);
    }
    wake_.notify_all();
    if (!error.empty()) return make_error(error);
    return {};
  }

 private:
  // The output's thread: the GL context is current here and only here.
  void run(std::promise<Status>& opened) {
    render::KmsOutputOptions options;
    options.device = config_.device.empty() ? "/dev/dri/card0" : config_.device;
    options.connector = config_.connector;
    options.requested = config_.resolution;
    options.requested_hz = config_.refresh_hz;
    auto output = render::KmsOutput::open(options);
    if (!output) {
      opened.set_value(make_error(fmt::format("projector {}: {}", config_.name, output.error().message)));
      return;
    }
    // The renderer only draws images here: any pinhole of the output's size will do.
    const ImageSize size = (*output)->size();
    render::VirtualProjector flat{CameraModel(size, {static_cast<double>(size.width), static_cast<double>(size.width),
                                                     size.width / 2.0, size.height / 2.0}),
                                  {}};
    auto renderer = render::ProjectorRenderer::create(flat);
    if (!renderer) {
      opened.set_value(make_error(fmt::format("projector {}: {}", config_.name, renderer.error().message)));
      return;
    }
    logger().info("projector {}: {} on {}, {}x{} ({})", config_.name, (*output)->connector(), (*output)->device(), size.width, size.height,
                  (*output)->mode_reason());
    opened.set_value(Status{});
    const render::PresentStep present = render::present_by_kms(**output);
    for (;;) {
      cv::Mat image;
      {
        std::unique_lock lock(mutex_);
        wake_.wait(lock, [&] { return stopping_ || has_pending_; });
        if (stopping_) break;
        image = std::move(pending_);
        pending_ = cv::Mat();
        has_pending_ = false;
      }
      Status s = (*renderer)->draw_image(image);
      if (s) s = present(**renderer, render::FrameInfo{});
      if (!s) {
        logger().error("{}", s.error().message);
        std::lock_guard lock(mutex_);
        last_error_ = fmt::format("projector {}: {}", config_.name, s.error().message);
      }
    }
    renderer->reset();  // before the output and its context
  }

  ProjectorConfig config_;
  std::thread thread_;
  std::mutex mutex_;
  std::condition_variable wake_;
  cv::Mat pending_;
  bool has_pending_ = false, stopping_ = false;
  std::string last_error_;
};

}  // namespace

Result<std::unique_ptr<ProjectorOutput>> open_kms_projector(const ProjectorConfig& config) {
  auto projector = std::make_unique<KmsProjector>(config);
  if (auto s = projector->open(); !s) return s.error();
  return std::unique_ptr<ProjectorOutput>(std::move(projector));
}

}  // namespace touchshell::app
