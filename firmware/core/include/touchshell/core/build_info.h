#pragma once
// What this build contains: its version and which hardware backends were compiled in.

#include <span>
#include <string_view>

namespace touchshell {

struct BackendInfo {
  std::string_view name;  // as in board files: v4l2, libcamera, gpiod, kms, alsa
  bool built;
};

std::string_view version();
std::span<const BackendInfo> hardware_backends();
bool backend_built(std::string_view name);

}  // namespace touchshell
