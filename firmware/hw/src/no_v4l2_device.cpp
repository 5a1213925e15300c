// This build has no libv4l2: no system V4L2 device (the camera logic is still built and tested).
#include "touchshell/hw/v4l2_camera.h"

namespace touchshell::hw {

std::unique_ptr<V4l2Device> make_system_v4l2_device() { return nullptr; }

}  // namespace touchshell::hw
