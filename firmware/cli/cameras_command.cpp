// touchshell cameras list: every camera this machine has, for writing a board file.
#include <fmt/format.h>

#include "commands.h"
#include "touchshell/hw/camera_inventory.h"
#include "touchshell/hw/libcamera_camera.h"

namespace touchshell::cli {

void add_cameras_commands(CLI::App& app, int& result) {
  CLI::App* cameras = app.add_subcommand("cameras", "The cameras this machine has");
  cameras->require_subcommand(1);
  auto dev = std::make_shared<std::string>("/dev");
  CLI::App* list = cameras->add_subcommand(
      "list", "List every V4L2 and libcamera camera with its formats, sizes, rates and controls, by the names a board file "
              "uses. Exit 0, also when there is none (it says so)");
  list->add_option("--dev", *dev, "where the device nodes are (default /dev)");
  list->callback([dev, &result] {
    std::vector<hw::V4l2NodeInfo> nodes;
    std::string v4l2_note;
    if (!hw::make_system_v4l2_device()) {
      v4l2_note = "this build has no V4L2 backend; install libv4l-dev (toolchain/setup-host.sh) and rebuild";
    } else {
      for (const auto& [node, links] : hw::v4l2_nodes(*dev)) {
        auto device = hw::make_system_v4l2_device();
        auto described = hw::describe_v4l2_node(*device, node);
        hw::V4l2NodeInfo info = described ? *described : hw::V4l2NodeInfo{};
        if (!described) {
          info.node = node;
          info.problem = described.error().message;
        }
        info.links = links;
        nodes.push_back(std::move(info));
      }
    }
    if (v4l2_note.empty() && nodes.empty()) {
      v4l2_note = fmt::format("no V4L2 video nodes ({}/video*): no USB or V4L2 camera is attached", *dev);
    }
    std::vector<hw::LibcameraCameraInfo> libcameras;
    std::string libcamera_note;
    if (auto system = hw::system_libcamera(); !system) {
      libcamera_note = system.error().message;
    } else {
      libcameras = (*system)->cameras();
    }
    fmt::print("{}", hw::format_camera_inventory(nodes, v4l2_note, libcameras, libcamera_note));
    result = kExitOk;
  });
}

}  // namespace touchshell::cli
