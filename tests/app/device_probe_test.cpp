#include "touchshell/app/device_probe.h"

#include <gtest/gtest.h>

#include <set>

#include "touchshell/core/build_info.h"

namespace touchshell::app {
namespace {

Board real_board() {
  Board b;
  b.name = "bench";
  b.cameras = {{"cam0", CameraBackend::v4l2, "/dev/video0", {640, 480}, 60, {}},
               {"cam1", CameraBackend::v4l2, "/dev/video2", {640, 480}, 60, {}}};
  b.projectors = {{"proj0", ProjectorBackend::kms, "/dev/dri/card0", "HDMI-A-1", {1920, 1080}, 60}};
  b.gpio = {{"status_led", "gpiochip0", 17, false}, {"recalibrate_button", "/dev/gpiochip1", 3, true}};
  return b;
}

const DeviceProbe& find(const std::vector<DeviceProbe>& probes, const std::string& name) {
  for (const auto& p : probes) {
    if (p.name == name) return p;
  }
  throw std::runtime_error("no probe for " + name);
}

TEST(ProbeDevices, ReportsPresentAndMissingNodes) {
  const std::set<std::filesystem::path> present = {"/dev/video0", "/dev/dri/card0", "/dev/gpiochip0"};
  const auto probes = probe_devices(real_board(), [&](const auto& p) { return present.count(p) > 0; });
  ASSERT_EQ(probes.size(), 5u);
  auto expect = [&](const std::string& name, const char* backend_name, ProbeStatus when_built) {
    const auto& p = find(probes, name);
    EXPECT_EQ(p.status, backend_built(backend_name) ? when_built : ProbeStatus::backend_not_built)
        << name << ": " << p.detail;
  };
  expect("cam0", "v4l2", ProbeStatus::available);
  expect("cam1", "v4l2", ProbeStatus::missing);
  expect("proj0", "kms", ProbeStatus::available);
  expect("status_led", "gpiod", ProbeStatus::available);           // gpiochip0 -> /dev/gpiochip0
  expect("recalibrate_button", "gpiod", ProbeStatus::missing);
  if (backend_built("v4l2")) {
    EXPECT_NE(find(probes, "cam1").detail.find("/dev/video2 is not there"), std::string::npos);
  }
}

TEST(ProbeDevices, AReplayCameraNeedsItsRecordingAndAnOffscreenProjectorNothing) {
  Board b;
  b.cameras = {{"cam0", CameraBackend::replay, "/rec/cam0", {640, 480}, 60, {}}, {"cam1", CameraBackend::replay, "/rec/cam1", {640, 480}, 60, {}}};
  b.projectors = {{"proj0", ProjectorBackend::offscreen, "", "", {1920, 1080}, 60}};
  const auto probes = probe_devices(b, [](const auto& p) { return p == "/rec/cam0/frames.csv"; });
  EXPECT_EQ(find(probes, "cam0").status, ProbeStatus::available);
  EXPECT_EQ(find(probes, "cam1").status, ProbeStatus::missing);
  EXPECT_NE(find(probes, "cam1").detail.find("/rec/cam1/frames.csv is not there"), std::string::npos);
  EXPECT_EQ(find(probes, "proj0").status, ProbeStatus::available);
}

TEST(ProbeDevices, SimDevicesAreTheSimulatedRig) {
  Board b;
  b.cameras = {{"cam0", CameraBackend::sim, "", {640, 480}, 60, {}}};
  b.projectors = {{"proj0", ProjectorBackend::sim, "", "", {1920, 1080}, 60}};
  b.gpio = {{"status_led", "sim", 7, false}};
  const auto probes = probe_devices(b, [](const auto&) { return false; });
  ASSERT_EQ(probes.size(), 3u);
  for (const auto& p : probes) {
    EXPECT_EQ(p.status, ProbeStatus::available);
    EXPECT_EQ(p.detail, "simulated rig");
  }
}

}  // namespace
}  // namespace touchshell::app
