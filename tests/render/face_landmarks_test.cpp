#include "touchshell/render/face_landmarks.h"

#include <gtest/gtest.h>
#include <fmt/format.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <map>

#include "placed_shell.h"
#include "touchshell/sim/shells.h"

namespace touchshell::render {
namespace {

// Distances (mm) between found and true landmarks, by name; a landmark not found is missing.
std::map<std::string, double> errors_of(const ScanLandmarks& found, const PlacedShell& shell,
                                        const std::vector<sim::ShellLandmark>& truth) {
  std::map<std::string, double> out;
  for (const sim::ShellLandmark& t : truth) {
    const auto which = face_landmark_from_name(t.name);
    EXPECT_TRUE(which) << t.name;
    if (!which || !found[*which].found) continue;
    out[t.name] = (found[*which].position - shell.to_scan(t.position_mm)).norm();
  }
  return out;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}

TEST(FaceLandmarks, NamesRoundTrip) {
  for (const std::string_view name : face_landmark_names()) {
    const auto which = face_landmark_from_name(name);
    ASSERT_TRUE(which) << name;
    EXPECT_EQ(face_landmark_names()[static_cast<size_t>(*which)], name);
  }
  EXPECT_FALSE(face_landmark_from_name("ear_lobe"));
}

// The procedural head with its proportions varied by seed (face length, eye spacing, nose
// and mouth height, each 0.8..1.2): every landmark found, near where the shell has it.
TEST(FaceLandmarks, FindsEveryLandmarkOnTwentyVariedHeads) {
  std::map<std::string, std::vector<double>> by_name;
  std::vector<double> all;
  for (unsigned seed = 1; seed <= 20; ++seed) {
    const sim::FaceProportions proportions = sim::FaceProportions::varied(seed);
    const PlacedShell shell = placed(sim::procedural_head(proportions));
    auto found = find_face_landmarks(shell.mesh, shell.frame);
    ASSERT_TRUE(found) << found.error().message;
    const auto errors = errors_of(*found, shell, sim::procedural_head_landmarks(proportions));
    EXPECT_EQ(errors.size(), kFaceLandmarkCount) << "seed " << seed;
    for (const FoundLandmark& l : found->points) EXPECT_GT(l.confidence, 0.3) << "seed " << seed;
    for (const auto& [name, e] : errors) {
      by_name[name].push_back(e), all.push_back(e);
      if (e > 4) std::cout << fmt::format("seed {} {}: {:.1f} mm\n", seed, name, e);
    }
    EXPECT_LT(found->asymmetry_mm, 0.5) << "seed " << seed;
  }
  // About 1.5 times the worst of the twenty as measured on 2026-12-25 (true geometry), so that
  // a regression fails: the subnasale and the chin are the least sharp features of this
  // shell (the deepest relief under a broad nose, a broad bump on the shell's lower edge).
  const std::map<std::string, double> worst_allowed = {
      {"nose_tip", 2.1},          {"subnasale", 5.8},          {"upper_lip", 1.0},       {"stomion", 1.0},
      {"lower_lip", 2.8},         {"chin", 5.3},               {"mouth_corner_left", 1.3}, {"mouth_corner_right", 1.3},
      {"eye_inner_left", 1.5},    {"eye_inner_right", 1.5},    {"eye_outer_left", 1.7},  {"eye_outer_right", 1.7}};
  for (const auto& [name, e] : by_name) {
    const double worst = *std::max_element(e.begin(), e.end());
    std::cout << fmt::format("{:>20}: median {:.2f} mm, worst {:.2f} mm over {}\n", name, median(e), worst, e.size());
    EXPECT_LT(worst, worst_allowed.at(name)) << name;
  }
  std::cout << fmt::format("all: median {:.2f} mm, worst {:.2f} mm\n", median(all), *std::max_element(all.begin(), all.end()));
  EXPECT_LT(median(all), 1.0);
}

TEST(FaceLandmarks, FindsTheCartoonHeadsLandmarks) {
  const PlacedShell shell = placed(sim::cartoon_head());
  auto found = find_face_landmarks(shell.mesh, shell.frame);
  ASSERT_TRUE(found) << found.error().message;
  const auto errors = errors_of(*found, shell, sim::cartoon_head_landmarks());
  // Held at about 1.5 times what it measures (2026-12-25, true geometry), and at least 1 mm.
  for (const auto& [name, e] : errors) {
    std::cout << fmt::format("{:>20}: {:.2f} mm\n", name, e);
    EXPECT_LT(e, name == "subnasale" || name == "upper_lip" ? 4.7 : 2.2) << name;
  }
  EXPECT_EQ(errors.size(), kFaceLandmarkCount);
}

TEST(FaceLandmarks, RefusesWhatCannotHoldAFace) {
  TriangleMesh tiny;
  tiny.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  tiny.triangles = {{0, 1, 2}};
  auto few = find_face_landmarks(tiny, {});
  ASSERT_FALSE(few);
  EXPECT_NE(few.error().message.find("too few"), std::string::npos);
  FaceFrame parallel;
  parallel.up = parallel.forward;
  auto bad = find_face_landmarks(sim::procedural_head(), parallel);
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("parallel"), std::string::npos);
  // A flat panel has no face: nothing is found, and nothing is made up.
  FaceFrame square_on;
  square_on.up = Eigen::Vector3d::UnitY();
  auto flat = find_face_landmarks(sim::plane_shell(), square_on);
  ASSERT_TRUE(flat) << flat.error().message;
  for (FaceLandmark l : {FaceLandmark::upper_lip, FaceLandmark::stomion, FaceLandmark::chin, FaceLandmark::eye_inner_left,
                         FaceLandmark::mouth_corner_right}) {
    EXPECT_FALSE((*flat)[l].found) << face_landmark_names()[static_cast<size_t>(l)];
  }
}

}  // namespace
}  // namespace touchshell::render
