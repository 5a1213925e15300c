#pragma once
// Every camera the machine has, for a person writing a board file (`touchshell cameras
// list`): the V4L2 capture nodes with their stable links, formats, sizes, rates and controls,
// and libcamera's cameras with their ids, models, streams and controls. A node that is no
// capture device (a metadata node, an ISP's pieces that libcamera drives) is listed as such.

#include <filesystem>
#include <string>
#include <vector>

#include "touchshell/hw/libcamera_stream.h"
#include "touchshell/hw/v4l2_camera.h"
#include "touchshell/hw/v4l2_enumerate.h"

namespace touchshell::hw {

struct V4l2NodeInfo {
  std::string node;                // /dev/videoN
  std::vector<std::string> links;  // /dev/v4l/by-path/... and by-id/...: what a board should name
  std::string card, driver, bus;
  bool capture = false;  // a streaming capture node: one a board's v4l2 camera can be
  std::vector<OfferedFormat> formats;
  std::vector<V4l2ControlInfo> controls;
  std::string problem;  // why it could not be described (it cannot be opened, it is no V4L2 node)
};

// Opens `node` through `device`, asks what it is and offers, and closes it. The error names
// the node.
Result<V4l2NodeInfo> describe_v4l2_node(V4l2Device& device, const std::string& node);

// The /dev/videoN nodes under `dev`, in number order, each with the links to it under
// dev/v4l/by-path and dev/v4l/by-id.
std::vector<std::pair<std::string, std::vector<std::string>>> v4l2_nodes(const std::filesystem::path& dev);

// What `touchshell cameras list` prints. A note (empty: none) stands for a backend's list
// when it could not be made ("this build has no libcamera backend").
std::string format_camera_inventory(const std::vector<V4l2NodeInfo>& v4l2, const std::string& v4l2_note,
                                    const std::vector<LibcameraCameraInfo>& libcamera, const std::string& libcamera_note);

}  // namespace touchshell::hw
