// This build has no libcamera: no system cameras (the camera logic is still built and tested).
#include "touchshell/hw/libcamera_camera.h"

namespace touchshell::hw {

Result<std::shared_ptr<LibcameraSystem>> system_libcamera() {
  return make_error("this build has no libcamera backend; install libcamera-dev (toolchain/setup-host.sh) and rebuild");
}

}  // namespace touchshell::hw
