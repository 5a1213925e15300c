// The guided camera calibration's decisions on synthetic sightings: a board projected through
// two pinhole cameras 120 mm apart, held still or moving, seen whole or cut by an image edge.
#include "touchshell/calib/guided_capture.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

namespace touchshell::calib {
namespace {

const CheckerboardSpec kBoard{10, 7, 25};  // 9 x 6 inner corners, 200 x 125 mm between the outer ones
constexpr Nanoseconds kFrame = 16'666'667;

CameraModel camera_model() { return *CameraModel::create({640, 480}, {520, 520, 320, 240}, {}); }

// Where camera `index` (0 at the origin, 1 at x = 120 mm, both looking down +z) sees the
// board's inner corners with the board at `centre_mm`, turned by `tilt_deg` about its
// vertical axis: each corner in the image, with its id. `jitter_px` adds noise.
BoardCorners project_board(int index, const Eigen::Vector3d& centre_mm, double tilt_deg, double jitter_px, uint32_t seed) {
  const CameraModel model = camera_model();
  std::mt19937 rng(seed + static_cast<uint32_t>(index) * 7919u);
  std::normal_distribution<double> noise(0, jitter_px);
  const Eigen::Matrix3d turn = Eigen::AngleAxisd(tilt_deg * 3.14159265358979 / 180, Eigen::Vector3d::UnitY()).toRotationMatrix();
  BoardCorners out;
  for (int j = 0; j < kBoard.inner_y(); ++j) {
    for (int i = 0; i < kBoard.inner_x(); ++i) {
      const Eigen::Vector3d local((i - (kBoard.inner_x() - 1) / 2.0) * kBoard.square_mm, (j - (kBoard.inner_y() - 1) / 2.0) * kBoard.square_mm, 0);
      Eigen::Vector3d p = centre_mm + turn * local;
      p.x() -= 120.0 * index;
      auto pixel = model.project(p);
      if (!pixel || !model.contains(*pixel)) continue;
      out.points.emplace_back(static_cast<float>(pixel->x() + (jitter_px > 0 ? noise(rng) : 0)), static_cast<float>(pixel->y() + (jitter_px > 0 ? noise(rng) : 0)));
      out.ids.push_back(j * kBoard.inner_x() + i);
    }
  }
  return out;
}

// A checkerboard: the whole board in row order, or nullopt when a corner leaves the image.
Sighting sight(int index, const Eigen::Vector3d& centre_mm, double tilt_deg, double jitter_px = 0, uint32_t seed = 1) {
  BoardCorners seen = project_board(index, centre_mm, tilt_deg, jitter_px, seed);
  if (seen.size() != static_cast<size_t>(kBoard.corner_count())) return std::nullopt;
  return BoardCorners(std::move(seen.points));
}

// The same board as a ChArUco board: a camera reports the corners in its image, numbered.
CheckerboardSpec charuco_board() {
  CheckerboardSpec spec = kBoard;
  spec.pattern = BoardPattern::charuco;
  spec.marker_mm = 18;
  spec.dictionary = "DICT_4X4_50";
  return spec;
}

Sighting sight_charuco(int index, const Eigen::Vector3d& centre_mm, double tilt_deg, double jitter_px = 0, uint32_t seed = 1) {
  BoardCorners seen = project_board(index, centre_mm, tilt_deg, jitter_px, seed);
  if (seen.size() < kMinCharucoCorners) return std::nullopt;
  return seen;
}

GuidedCapture two_cameras(GuidedCaptureOptions options = {}) {
  return GuidedCapture({"cam0", "cam1"}, {{640, 480}, {640, 480}}, kBoard, options);
}

// Holds the board at a pose for `seconds` at 60 fps (noise 0.05 px); the decisions made.
std::vector<GuidedDecision> hold(GuidedCapture& g, Nanoseconds& t, const Eigen::Vector3d& centre, double tilt_deg, double seconds) {
  std::vector<GuidedDecision> out;
  for (int k = 0; k < static_cast<int>(seconds * 60); ++k) {
    t += kFrame;
    out.push_back(g.observe(t, {sight(0, centre, tilt_deg, 0.05, static_cast<uint32_t>(k)), sight(1, centre, tilt_deg, 0.05, static_cast<uint32_t>(k))}));
  }
  return out;
}

int kept(const std::vector<GuidedDecision>& decisions) {
  return static_cast<int>(std::count_if(decisions.begin(), decisions.end(), [](const GuidedDecision& d) { return d.kept; }));
}

TEST(GuidedCapture, AStillBoardIsKeptOnceAfterThreeTenthsOfASecond) {
  GuidedCapture g = two_cameras();
  Nanoseconds t = 0;
  const auto decisions = hold(g, t, {60, 0, 600}, 0, 1.0);
  ASSERT_EQ(kept(decisions), 1);
  const auto first = std::find_if(decisions.begin(), decisions.end(), [](const GuidedDecision& d) { return d.kept; });
  const double at_s = static_cast<double>(first - decisions.begin() + 1) * kFrame / 1e9;
  EXPECT_NEAR(at_s, 0.32, 0.03) << "still for 0.3 s from the first frame that did not move";
  EXPECT_EQ(first->in_view, (std::vector<bool>{true, true}));
  EXPECT_NE(decisions.back().why.find("kept already"), std::string::npos) << decisions.back().why;
  EXPECT_EQ(g.pair_views(0, 1), 1);
  ASSERT_EQ(g.views().size(), 1u);
  // The kept corners are the mean over the still frames: nearer the truth than one frame's
  // (noise 0.05 px each).
  const Sighting truth = sight(0, {60, 0, 600}, 0);
  double error = 0;
  for (size_t k = 0; k < truth->size(); ++k) error = std::max(error, static_cast<double>(cv::norm((*g.views()[0][0])[k] - (*truth)[k])));
  EXPECT_LT(error, 0.08) << "19 frames averaged: the worst of 54 corners under about 4 sigma / sqrt(19)";
  const auto observations = g.observations();
  ASSERT_EQ(observations.size(), 2u);
  EXPECT_EQ(observations[1].name, "cam1");
  ASSERT_EQ(observations[1].views.size(), 1u);
  EXPECT_EQ(observations[1].views[0].view, 0);
}

TEST(GuidedCapture, AMovingBoardIsNeverKept) {
  GuidedCapture g = two_cameras();
  Nanoseconds t = 0;
  std::vector<GuidedDecision> decisions;
  for (int k = 0; k < 60; ++k) {  // 1.5 mm a frame at 600 mm: about 1.3 px a frame
    t += kFrame;
    const Eigen::Vector3d centre(20 + 1.5 * k, 0, 600);
    decisions.push_back(g.observe(t, {sight(0, centre, 0), sight(1, centre, 0)}));
  }
  EXPECT_EQ(kept(decisions), 0);
  EXPECT_NE(decisions.back().why.find("moving"), std::string::npos) << decisions.back().why;
  // Slower than 0.5 px a frame counts as still: a hand is never perfectly steady.
  GuidedCapture slow = two_cameras();
  t = 0;
  int slow_kept = 0;
  for (int k = 0; k < 40; ++k) {
    t += kFrame;
    const Eigen::Vector3d centre(60 + 0.2 * k, 0, 600);  // about 0.17 px a frame
    slow_kept += slow.observe(t, {sight(0, centre, 0), sight(1, centre, 0)}).kept;
  }
  EXPECT_EQ(slow_kept, 1);
}

TEST(GuidedCapture, ABoardCutByTheImageEdgeIsNotInViewThere) {
  GuidedCapture g = two_cameras();
  Nanoseconds t = 0;
  const Eigen::Vector3d centre(-150, 0, 600);  // whole in camera 0, beyond camera 1's left edge
  ASSERT_TRUE(sight(0, centre, 0));
  ASSERT_FALSE(sight(1, centre, 0));
  const auto decisions = hold(g, t, centre, 0, 0.6);
  ASSERT_EQ(kept(decisions), 1);
  EXPECT_EQ(decisions.back().in_view, (std::vector<bool>{true, false}));
  EXPECT_EQ(g.progress()[0].views, 1);
  EXPECT_EQ(g.progress()[1].views, 0);
  EXPECT_EQ(g.pair_views(0, 1), 0);
  bool named = false;
  for (const auto& r : g.not_done()) named = named || r.find("camera cam1 shares too few views") != std::string::npos;
  EXPECT_TRUE(named) << "a camera that shares no view with the others is named";
}

// A person's session: poses over the image, near and far, tilted, each held 0.5 s and
// moved between. The gates pass, and only then, with a reason for each that does not.
TEST(GuidedCapture, ASessionOverTheImageTiltsAndDistancesPassesItsGates) {
  GuidedCapture g = two_cameras();
  Nanoseconds t = 0;
  hold(g, t, {60, 0, 600}, 0, 0.5);
  const auto early = g.not_done();
  ASSERT_FALSE(early.empty());
  const auto mentions = [&](const std::string& what) {
    return std::any_of(early.begin(), early.end(), [&](const std::string& r) { return r.find(what) != std::string::npos; });
  };
  EXPECT_TRUE(mentions("camera cam0: 1 views of the 15 needed"));
  EXPECT_TRUE(mentions("tilt the board more"));
  EXPECT_TRUE(mentions("bring the board nearer, then farther"));
  EXPECT_TRUE(mentions("toward its edges and corners"));

  int poses = 0;
  for (double z : {350.0, 700.0}) {
    for (double x : {-60.0, 0.0, 60.0, 120.0, 180.0}) {
      for (double y : {-70.0, 0.0, 70.0}) {
        for (double tilt : {0.0, 35.0}) {
          hold(g, t, {x, y, z}, tilt, 0.5);
          ++poses;
        }
      }
    }
  }
  // Coverage is there; the RMS gate waits for each camera's calibration on its views.
  const auto before_rms = g.not_done();
  ASSERT_EQ(before_rms.size(), 2u);
  EXPECT_NE(before_rms[0].find("camera cam0: its RMS is not known yet"), std::string::npos) << before_rms[0];
  g.set_rms(0, 0.8);
  g.set_rms(1, 0.2);
  ASSERT_EQ(g.not_done().size(), 1u);
  EXPECT_NE(g.not_done()[0].find("camera cam0: RMS 0.80 px, over 0.50 px"), std::string::npos) << g.not_done()[0];
  g.set_rms(0, 0.2);
  for (const auto& reason : g.not_done()) ADD_FAILURE() << reason;
  for (const auto& p : g.progress()) {
    EXPECT_GE(p.views, 15) << p.name;
    EXPECT_LE(p.views, poses + 1) << p.name;
    EXPECT_GE(p.cells, 0.6) << p.name;
    EXPECT_GE(p.tilt_bins, 2) << p.name;
    EXPECT_GE(p.size_bins, 2) << p.name;
  }
  EXPECT_GE(g.pair_views(0, 1), 3);
}

// A ChArUco board cut by camera 1's left edge is still a view there, of the corners it
// sees; and a pair counts only with corners both cameras found.
TEST(GuidedCapture, AChArUcoBoardCutByTheImageEdgeIsAViewOfWhatIsSeen) {
  GuidedCapture g({"cam0", "cam1"}, {{640, 480}, {640, 480}}, charuco_board());
  Nanoseconds t = 0;
  const Eigen::Vector3d centre(-200, 0, 600);  // whole in camera 0; cut by camera 1's left edge
  ASSERT_FALSE(sight(1, centre, 0)) << "a checkerboard would not count in camera 1";
  const Sighting cut = sight_charuco(1, centre, 0);
  ASSERT_TRUE(cut);
  ASSERT_LT(cut->size(), 54u);
  GuidedDecision last;
  int kept_views = 0;
  for (int k = 0; k < 36; ++k) {
    t += kFrame;
    last = g.observe(t, {sight_charuco(0, centre, 0, 0.05, static_cast<uint32_t>(k)), sight_charuco(1, centre, 0, 0.05, static_cast<uint32_t>(k))});
    kept_views += last.kept;
  }
  ASSERT_EQ(kept_views, 1) << last.why;
  EXPECT_EQ(last.in_view, (std::vector<bool>{true, true}));
  ASSERT_TRUE(g.views()[0][1]);
  EXPECT_EQ(g.views()[0][1]->ids, cut->ids) << "the kept view has the corners camera 1 saw";
  EXPECT_EQ(g.pair_views(0, 1), 1);
  const auto observations = g.observations();
  ASSERT_EQ(observations[1].views.size(), 1u);
  EXPECT_EQ(observations[1].views[0].ids, cut->ids);

  // Camera 0 sees only the board's right part and camera 1 only its left: no corner in
  // common, so no pair view, though both see the board.
  GuidedCapture apart({"cam0", "cam1"}, {{640, 480}, {640, 480}}, charuco_board());
  BoardCorners right, left;
  for (size_t k = 0; k < cut->size(); ++k) {
    (cut->ids[k] % 9 < 6 ? left : right).points.push_back(cut->points[k]);
    (cut->ids[k] % 9 < 6 ? left : right).ids.push_back(cut->ids[k]);
  }
  ASSERT_GE(left.size(), kMinCharucoCorners);
  ASSERT_GE(right.size(), kMinCharucoCorners);
  t = 0;
  for (int k = 0; k < 36; ++k) {
    t += kFrame;
    apart.observe(t, {right, left});
  }
  EXPECT_EQ(apart.progress()[0].views, 1);
  EXPECT_EQ(apart.progress()[1].views, 1);
  EXPECT_EQ(apart.pair_views(0, 1), 0);
}

// A ChArUco corner found in one frame and lost in the next (at an edge, in noise) does not
// break the stillness; the kept view has the corners found in every still frame.
TEST(GuidedCapture, AChArUcoCornerThatComesAndGoesIsLeftOutOfTheView) {
  GuidedCapture g({"cam0", "cam1"}, {{640, 480}, {640, 480}}, charuco_board());
  const Sighting full = sight_charuco(0, {60, 0, 600}, 0);
  ASSERT_TRUE(full);
  BoardCorners less = *full;
  less.points.pop_back();
  less.ids.pop_back();
  Nanoseconds t = 0;
  int kept_views = 0;
  for (int k = 0; k < 30; ++k) {
    t += kFrame;
    kept_views += g.observe(t, {k % 2 == 0 ? *full : less, std::nullopt}).kept;
  }
  ASSERT_EQ(kept_views, 1);
  ASSERT_TRUE(g.views()[0][0]);
  EXPECT_EQ(g.views()[0][0]->ids, less.ids) << "the corner missing from every other frame is not in the view";
  // A board that moves is not still, whichever corners it shows.
  GuidedCapture moving({"cam0", "cam1"}, {{640, 480}, {640, 480}}, charuco_board());
  int moving_kept = 0;
  for (int k = 0; k < 60; ++k) {
    t += kFrame;
    moving_kept += moving.observe(t, {sight_charuco(0, {60.0 + k, 0, 600}, 0), std::nullopt}).kept;
  }
  EXPECT_EQ(moving_kept, 0);
}

// A sighting that is not of this board (a corner id past its corners, ids that do not match
// the points, a checkerboard in part) is taken as no sighting, not trusted.
TEST(GuidedCapture, ASightingNotOfThisBoardIsNotInView) {
  GuidedCapture charuco({"cam0", "cam1"}, {{640, 480}, {640, 480}}, charuco_board());
  BoardCorners bad = *sight_charuco(0, {60, 0, 600}, 0);
  bad.ids.back() = 54;  // the board has 54 corners, 0 to 53
  BoardCorners short_ids = *sight_charuco(0, {60, 0, 600}, 0);
  short_ids.ids.pop_back();
  Nanoseconds t = 0;
  for (int k = 0; k < 30; ++k) {
    t += kFrame;
    const GuidedDecision d = charuco.observe(t, {k % 2 == 0 ? bad : short_ids, std::nullopt});
    EXPECT_EQ(d.in_view, (std::vector<bool>{false, false}));
    EXPECT_FALSE(d.kept);
  }
  GuidedCapture checkerboard = two_cameras();
  BoardCorners part = *sight(0, {60, 0, 600}, 0);
  part.points.pop_back();
  EXPECT_EQ(checkerboard.observe(kFrame, {part, std::nullopt}).in_view, (std::vector<bool>{false, false}));
}

TEST(GuidedCapture, OptionsOutOfRangeAreRefused) {
  GuidedCaptureOptions o;
  EXPECT_TRUE(o.check());
  o.still_px = 0;
  EXPECT_FALSE(o.check());
  o = {};
  o.min_tilt_bins = 5;
  EXPECT_FALSE(o.check());
}

}  // namespace
}  // namespace touchshell::calib
