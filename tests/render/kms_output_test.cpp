// The KMS output's pure parts, without hardware: connector names, modes from libdrm's mode
// info, the connector choice, and open()'s errors on paths that are not a display.
#include "touchshell/render/kms_output.h"

#include <gtest/gtest.h>
#include <xf86drmMode.h>

#include <cstdio>
#include <cstring>

namespace touchshell::render {
namespace {

TEST(ConnectorName, IsTheKernelsNameTypeThenIndex) {
  EXPECT_EQ(connector_name(DRM_MODE_CONNECTOR_HDMIA, 1), "HDMI-A-1");
  EXPECT_EQ(connector_name(DRM_MODE_CONNECTOR_HDMIB, 1), "HDMI-B-1");
  EXPECT_EQ(connector_name(DRM_MODE_CONNECTOR_DisplayPort, 2), "DP-2");
  EXPECT_EQ(connector_name(DRM_MODE_CONNECTOR_eDP, 1), "eDP-1");
  EXPECT_EQ(connector_name(DRM_MODE_CONNECTOR_VGA, 1), "VGA-1");
  EXPECT_EQ(connector_name(DRM_MODE_CONNECTOR_DVID, 1), "DVI-D-1");
  EXPECT_EQ(connector_name(DRM_MODE_CONNECTOR_DVII, 3), "DVI-I-3");
  EXPECT_EQ(connector_name(DRM_MODE_CONNECTOR_DSI, 1), "DSI-1");
  EXPECT_EQ(connector_name(DRM_MODE_CONNECTOR_LVDS, 1), "LVDS-1");
  EXPECT_EQ(connector_name(DRM_MODE_CONNECTOR_VIRTUAL, 1), "Virtual-1");
  EXPECT_EQ(connector_name(DRM_MODE_CONNECTOR_Unknown, 1), "Unknown-1");
}

TEST(ConnectorName, ATypeLibdrmDoesNotKnowKeepsItsNumber) {
  EXPECT_EQ(connector_name(999, 2), "Unknown999-2");
}

drmModeModeInfo make_mode(uint32_t clock_khz, uint16_t width, uint16_t htotal, uint16_t height, uint16_t vtotal,
                          uint32_t flags = 0, uint32_t type = DRM_MODE_TYPE_DRIVER) {
  drmModeModeInfo m{};
  m.clock = clock_khz;
  m.hdisplay = width;
  m.htotal = htotal;
  m.vdisplay = height;
  m.vtotal = vtotal;
  m.flags = flags;
  m.type = type;
  std::snprintf(m.name, sizeof m.name, "%ux%u%s", static_cast<unsigned>(width), static_cast<unsigned>(height), (flags & DRM_MODE_FLAG_INTERLACE) != 0 ? "i" : "");
  return m;
}

TEST(DisplayModeFrom, RefreshIsPixelClockOverFrameSize) {
  // CEA-861 1080p60: 148.5 MHz over 2200 x 1125 is exactly 60 Hz.
  const DisplayMode m = display_mode_from(make_mode(148500, 1920, 2200, 1080, 1125, 0, DRM_MODE_TYPE_DRIVER | DRM_MODE_TYPE_PREFERRED));
  EXPECT_EQ(m.width, 1920);
  EXPECT_EQ(m.height, 1080);
  EXPECT_DOUBLE_EQ(m.refresh_hz, 60.0);
  EXPECT_TRUE(m.preferred);
  EXPECT_EQ(m.name, "1920x1080");
}

TEST(DisplayModeFrom, KeepsTheFractionTheKernelWouldRoundAway) {
  // 1080p at 148.352 MHz is the NTSC-friendly 59.94 Hz, which the kernel's vrefresh rounds to
  // 60; choose_mode's half-hertz tolerance, not rounding here, makes it match a 60 Hz request.
  const DisplayMode m = display_mode_from(make_mode(148352, 1920, 2200, 1080, 1125));
  EXPECT_NEAR(m.refresh_hz, 59.94, 1e-3);
  EXPECT_FALSE(m.preferred);
}

TEST(DisplayModeFrom, AnInterlacedModeRefreshesOncePerField) {
  // 1080i: half the pixel clock of 1080p, and two fields a frame, so also 60 Hz.
  const DisplayMode m = display_mode_from(make_mode(74250, 1920, 2200, 1080, 1125, DRM_MODE_FLAG_INTERLACE));
  EXPECT_DOUBLE_EQ(m.refresh_hz, 60.0);
  EXPECT_EQ(m.name, "1920x1080i");
}

TEST(DisplayModeFrom, DoublescanAndVscanDivideTheRate) {
  // 320x240 doublescan (XFree86's mode): every line twice, 12.588 MHz / (400 x 262 x 2).
  const double expected = 12588e3 / (400.0 * 262 * 2);
  EXPECT_DOUBLE_EQ(display_mode_from(make_mode(12588, 320, 400, 240, 262, DRM_MODE_FLAG_DBLSCAN)).refresh_hz, expected);
  drmModeModeInfo vscan = make_mode(12588, 320, 400, 240, 262);
  vscan.vscan = 2;
  EXPECT_DOUBLE_EQ(display_mode_from(vscan).refresh_hz, expected);
  vscan.vscan = 1;  // 0 and 1 both mean each line once
  EXPECT_DOUBLE_EQ(display_mode_from(vscan).refresh_hz, expected * 2);
}

TEST(DisplayModeFrom, ZeroTotalsGiveZeroNotADivisionByZero) {
  EXPECT_EQ(display_mode_from(make_mode(148500, 1920, 0, 1080, 1125)).refresh_hz, 0.0);
  EXPECT_EQ(display_mode_from(make_mode(148500, 1920, 2200, 1080, 0)).refresh_hz, 0.0);
}

TEST(DisplayModeFrom, ANameThatFillsTheFieldNeedsNoTerminator) {
  drmModeModeInfo m = make_mode(148500, 1920, 2200, 1080, 1125);
  std::memset(m.name, 'x', sizeof m.name);  // no NUL: the kernel's field is fixed-size
  EXPECT_EQ(display_mode_from(m).name, std::string(sizeof m.name, 'x'));
}

const std::vector<ConnectorState> kConnectors{{"HDMI-A-1", false}, {"HDMI-A-2", true}, {"DP-1", true}, {"eDP-1", false}};

TEST(ChooseConnector, TakesTheRequestedOne) {
  const auto i = choose_connector(kConnectors, "DP-1");
  ASSERT_TRUE(i) << i.error().message;
  EXPECT_EQ(*i, 2u);
}

TEST(ChooseConnector, EmptyTakesTheFirstConnected) {
  const auto i = choose_connector(kConnectors, "");
  ASSERT_TRUE(i) << i.error().message;
  EXPECT_EQ(*i, 1u);
}

TEST(ChooseConnector, AMissingOneIsNamedWithWhatTheDeviceHas) {
  const auto i = choose_connector(kConnectors, "DP-3");
  ASSERT_FALSE(i);
  const std::string& message = i.error().message;
  EXPECT_NE(message.find("no connector DP-3"), std::string::npos) << message;
  EXPECT_NE(message.find("HDMI-A-1 (disconnected), HDMI-A-2 (connected), DP-1 (connected), eDP-1 (disconnected)"), std::string::npos)
      << message;
}

TEST(ChooseConnector, TheRequestedOneMustBeConnected) {
  const auto i = choose_connector(kConnectors, "HDMI-A-1");
  ASSERT_FALSE(i);
  EXPECT_NE(i.error().message.find("connector HDMI-A-1 is not connected"), std::string::npos) << i.error().message;
}

TEST(ChooseConnector, NoneConnectedIsAnError) {
  const std::vector<ConnectorState> none{{"HDMI-A-1", false}, {"DP-1", false}};
  const auto i = choose_connector(none, "");
  ASSERT_FALSE(i);
  EXPECT_NE(i.error().message.find("no connector is connected"), std::string::npos) << i.error().message;
  EXPECT_NE(i.error().message.find("HDMI-A-1 (disconnected), DP-1 (disconnected)"), std::string::npos) << i.error().message;
  const auto empty = choose_connector({}, "");
  ASSERT_FALSE(empty);
  EXPECT_NE(empty.error().message.find("the device has no connectors"), std::string::npos) << empty.error().message;
}

TEST(KmsOutput, OpeningAMissingDeviceNamesThePath) {
  KmsOutputOptions options;
  options.device = "/nonexistent/dri/card7";
  const auto output = KmsOutput::open(options);
  ASSERT_FALSE(output);
  const std::string& message = output.error().message;
  EXPECT_NE(message.find("open(/nonexistent/dri/card7)"), std::string::npos) << message;
  EXPECT_NE(message.find("No such file or directory"), std::string::npos) << message;
}

TEST(KmsOutput, AFileThatIsNotADisplayIsRefusedAtItsFirstDrmCall) {
  KmsOutputOptions options;
  options.device = "/dev/null";  // opens, but answers no KMS ioctl
  const auto output = KmsOutput::open(options);
  ASSERT_FALSE(output);
  EXPECT_NE(output.error().message.find("drmModeGetResources(/dev/null)"), std::string::npos) << output.error().message;
}

}  // namespace
}  // namespace touchshell::render
