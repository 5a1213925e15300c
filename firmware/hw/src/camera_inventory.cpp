#include "touchshell/hw/camera_inventory.h"

#include <fmt/format.h>
#include <linux/videodev2.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <system_error>

namespace touchshell::hw {
namespace {

std::string text_of(const uint8_t* bytes, size_t size) {
  const char* chars = reinterpret_cast<const char*>(bytes);
  return std::string(chars, strnlen(chars, size));
}

// The number of /dev/videoN, for number order (video10 after video9).
long node_number(const std::string& name) {
  const std::string digits = name.substr(std::string("video").size());
  return digits.empty() ? -1 : std::strtol(digits.c_str(), nullptr, 10);
}

std::string rates_text(const OfferedSize& s) {
  if (s.fps_range && s.fps.size() == 2) return fmt::format("{:g}-{:g} fps", s.fps[0], s.fps[1]);
  std::string out;
  for (double r : s.fps) out += fmt::format("{}{:g}", out.empty() ? "" : "/", r);
  return out + " fps";
}

}  // namespace

Result<V4l2NodeInfo> describe_v4l2_node(V4l2Device& device, const std::string& node) {
  if (device.open(node) != 0) {
    const int error = errno;
    return make_error(fmt::format("{}: cannot open: {} ({})", node, std::strerror(error),
                                  error == EACCES ? "add yourself to the video group" : std::to_string(error)));
  }
  V4l2NodeInfo info;
  info.node = node;
  const V4l2Call call = [&](unsigned long request, void* argument) { return device.ioctl(request, argument); };
  v4l2_capability capability{};
  if (call(VIDIOC_QUERYCAP, &capability) != 0) {
    const int error = errno;
    device.close();
    return make_error(fmt::format("{}: not a V4L2 device: {}", node, std::strerror(error)));
  }
  info.card = text_of(capability.card, sizeof capability.card);
  info.driver = text_of(capability.driver, sizeof capability.driver);
  info.bus = text_of(capability.bus_info, sizeof capability.bus_info);
  const uint32_t caps = (capability.capabilities & V4L2_CAP_DEVICE_CAPS) ? capability.device_caps : capability.capabilities;
  info.capture = (caps & V4L2_CAP_VIDEO_CAPTURE) && (caps & V4L2_CAP_STREAMING);
  if (info.capture) {
    info.formats = enumerate_v4l2_formats(call, std::nullopt, 0);
    info.controls = enumerate_v4l2_controls(call);
  }
  device.close();
  return info;
}

std::vector<std::pair<std::string, std::vector<std::string>>> v4l2_nodes(const std::filesystem::path& dev) {
  namespace fs = std::filesystem;
  std::vector<std::pair<std::string, std::vector<std::string>>> nodes;
  std::error_code error;
  for (const auto& entry : fs::directory_iterator(dev, error)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("video", 0) == 0 && node_number(name) >= 0) nodes.push_back({entry.path().string(), {}});
  }
  std::sort(nodes.begin(), nodes.end(), [](const auto& a, const auto& b) {
    return node_number(fs::path(a.first).filename().string()) < node_number(fs::path(b.first).filename().string());
  });
  for (const char* kind : {"by-path", "by-id"}) {
    for (const auto& entry : fs::directory_iterator(dev / "v4l" / kind, error)) {
      const fs::path target = fs::weakly_canonical(entry.path(), error);
      for (auto& [node, links] : nodes) {
        if (!error && target == fs::weakly_canonical(node, error)) links.push_back(entry.path().string());
      }
    }
  }
  return nodes;
}

std::string format_camera_inventory(const std::vector<V4l2NodeInfo>& v4l2, const std::string& v4l2_note,
                                    const std::vector<LibcameraCameraInfo>& libcamera, const std::string& libcamera_note) {
  std::string out = "V4L2 (a board camera with \"backend\": \"v4l2\" names the node, best by its by-path link):\n";
  if (!v4l2_note.empty()) {
    out += fmt::format("  {}\n", v4l2_note);
  } else if (v4l2.empty()) {
    out += "  no V4L2 video nodes on this machine (/dev/video*): no USB or V4L2 camera is attached\n";
  }
  for (const auto& n : v4l2) {
    if (!n.problem.empty()) {
      out += fmt::format("  {}\n", n.problem);
      for (const auto& link : n.links) out += fmt::format("    link {}\n", link);
      continue;
    }
    out += fmt::format("  {}: {} ({}, {})\n", n.node, n.card, n.driver, n.bus);
    for (const auto& link : n.links) out += fmt::format("    link {}\n", link);
    if (!n.capture) {
      out += "    not a capture device (a metadata node, or a piece of a pipeline that libcamera drives)\n";
      continue;
    }
    for (const auto& f : n.formats) {
      const bool converted = std::find(supported_pixel_formats().begin(), supported_pixel_formats().end(), f.fourcc) !=
                             supported_pixel_formats().end();
      std::string sizes;
      for (const auto& s : f.sizes) sizes += fmt::format("{}{}x{} at {}", sizes.empty() ? "" : ", ", s.size.width, s.size.height, rates_text(s));
      out += fmt::format("    format {}{}: {}\n", fourcc_name(f.fourcc), converted ? "" : " (not one touchshell reads)", sizes);
    }
    for (const auto& c : n.controls) {
      out += fmt::format("    control '{}' (0x{:08x}): {} to {}, step {}, default {}\n", c.name, c.id, c.minimum, c.maximum, c.step,
                         c.default_value);
    }
  }
  out += "libcamera (a board camera with \"backend\": \"libcamera\" names its id, or its model, or model#N):\n";
  if (!libcamera_note.empty()) {
    out += fmt::format("  {}\n", libcamera_note);
  } else if (libcamera.empty()) {
    out += "  libcamera finds no cameras on this machine\n";
  }
  for (const auto& c : libcamera) {
    out += fmt::format("  '{}': model {}{}\n", c.id, c.model.empty() ? "?" : c.model, c.location.empty() ? "" : ", " + c.location);
    const auto streams = [&](const char* role, const std::vector<LibcameraStreamOffer>& offers) {
      for (const auto& o : offers) {
        std::string sizes;
        for (const auto& s : o.sizes) sizes += fmt::format("{}{}x{}", sizes.empty() ? "" : ", ", s.width, s.height);
        out += fmt::format("    {} stream {}{}: {}\n", role, o.pixel_format, libcamera_grey_fourcc(o.pixel_format) ? "" : " (not one touchshell reads)",
                           sizes.empty() ? "no sizes listed" : sizes);
      }
    };
    streams("raw", c.raw);
    streams("processed", c.processed);
    for (const auto& k : c.controls) out += fmt::format("    control {}: {} to {}\n", k.name, k.min, k.max);
  }
  return out;
}

}  // namespace touchshell::hw
