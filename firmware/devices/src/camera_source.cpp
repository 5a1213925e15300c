#include "touchshell/devices/camera_source.h"

namespace touchshell {

Status start_cameras(std::span<CameraSource* const> cameras) {
  for (CameraSource* camera : cameras) {
    if (auto status = camera->start(); !status) return status;
  }
  return {};
}

}  // namespace touchshell
