// What `touchshell cameras list` says: a V4L2 node described through the ioctls a driver
// answers (the user-space device in front of a grey source), and the text for both backends.
#include "touchshell/hw/camera_inventory.h"

#include <gtest/gtest.h>
#include <linux/videodev2.h>

#include "touchshell/hw/user_space_v4l2.h"

namespace touchshell::hw {
namespace {

class GreySource final : public CameraSource {
 public:
  const std::string& name() const override { return name_; }
  ImageSize size() const override { return {320, 240}; }
  double fps() const override { return 90; }
  Status start() override { return {}; }
  void stop() override {}
  Result<Frame> next_frame() override { return make_error("unused"); }

 private:
  std::string name_ = "ir-cam";
};

TEST(DescribeV4l2Node, ListsWhatTheDriverSaysItIsOffersAndControls) {
  GreySource source;
  UserSpaceV4l2Device device(source);
  auto info = describe_v4l2_node(device, "/dev/video4");
  ASSERT_TRUE(info) << info.error().message;
  EXPECT_EQ(info->node, "/dev/video4");
  EXPECT_EQ(info->card, "ir-cam");
  EXPECT_EQ(info->driver, "touchshell");
  EXPECT_TRUE(info->capture);
  ASSERT_EQ(info->formats.size(), 1u);
  EXPECT_EQ(info->formats[0].fourcc, V4L2_PIX_FMT_GREY);
  ASSERT_EQ(info->formats[0].sizes.size(), 1u);
  EXPECT_EQ(info->formats[0].sizes[0].size, (ImageSize{320, 240}));
  EXPECT_EQ(info->formats[0].sizes[0].fps, std::vector<double>{90});
  std::vector<std::string> names;
  for (const auto& c : info->controls) names.push_back(c.name);
  EXPECT_EQ(names, (std::vector<std::string>{"Gain, Automatic", "Auto Exposure", "Exposure Time, Absolute", "Analogue Gain"}));
  EXPECT_EQ(info->controls[2].maximum, 10000);

  const std::string text = format_camera_inventory({*info}, "", {}, "");
  EXPECT_NE(text.find("  /dev/video4: ir-cam (touchshell, )"), std::string::npos) << text;
  EXPECT_NE(text.find("    format GREY: 320x240 at 90 fps"), std::string::npos) << text;
  EXPECT_NE(text.find("    control 'Exposure Time, Absolute' (0x009a0902): 1 to 10000, step 1, default 80"), std::string::npos) << text;
  EXPECT_NE(text.find("libcamera finds no cameras on this machine"), std::string::npos) << text;
}

TEST(FormatCameraInventory, SaysWhatANodeIsNotAndListsLibcamerasStreamsByTheNamesABoardUses) {
  V4l2NodeInfo metadata;
  metadata.node = "/dev/video1";
  metadata.card = "UVC Camera";
  metadata.driver = "uvcvideo";
  metadata.bus = "usb-xhci-hcd.0-1";
  metadata.links = {"/dev/v4l/by-path/platform-xhci-hcd.0-usb-0:1:1.0-video-index1"};
  V4l2NodeInfo broken;
  broken.node = "/dev/video9";
  broken.problem = "/dev/video9: cannot open: Permission denied (add yourself to the video group)";
  LibcameraCameraInfo csi;
  csi.id = "/base/axi/pcie@120000/rp1/i2c@88000/ov9281@60";
  csi.model = "ov9281";
  csi.raw = {{"R10_CSI2P", {{1280, 800}, {640, 400}}}, {"SBGGR10", {{640, 400}}}};
  csi.controls = {{"ExposureTime", "29", "66666"}};
  const std::string text = format_camera_inventory({metadata, broken}, "", {csi}, "");
  EXPECT_NE(text.find("    link /dev/v4l/by-path/platform-xhci-hcd.0-usb-0:1:1.0-video-index1\n    not a capture device"), std::string::npos) << text;
  EXPECT_NE(text.find("  /dev/video9: cannot open: Permission denied"), std::string::npos) << text;
  EXPECT_NE(text.find("  '/base/axi/pcie@120000/rp1/i2c@88000/ov9281@60': model ov9281\n"), std::string::npos) << text;
  EXPECT_NE(text.find("    raw stream R10_CSI2P: 1280x800, 640x400\n"), std::string::npos) << text;
  EXPECT_NE(text.find("    raw stream SBGGR10 (not one touchshell reads): 640x400\n"), std::string::npos) << text;
  EXPECT_NE(text.find("    control ExposureTime: 29 to 66666\n"), std::string::npos) << text;

  const std::string without = format_camera_inventory({}, "this build has no V4L2 backend", {}, "this build has no libcamera backend");
  EXPECT_NE(without.find("  this build has no V4L2 backend\n"), std::string::npos) << without;
  EXPECT_NE(without.find("  this build has no libcamera backend\n"), std::string::npos) << without;
}

}  // namespace
}  // namespace touchshell::hw
