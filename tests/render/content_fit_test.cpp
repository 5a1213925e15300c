#include "touchshell/render/content_fit.h"

#include <gtest/gtest.h>
#include <fmt/format.h>

#include <algorithm>
#include <map>

#include "placed_shell.h"
#include "touchshell/render/head_generator.h"
#include "touchshell/sim/shells.h"

namespace touchshell::render {
namespace {

const HeadContent& head() {
  static const HeadContent h = generate_default_head();
  return h;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}

// Where the fitted face puts each landmark against where the shell has it (mm).
std::vector<double> landmark_errors(const FittedHead& fitted, const PlacedShell& shell, const std::vector<sim::ShellLandmark>& truth,
                                    std::map<std::string, std::vector<double>>& by_name) {
  std::vector<double> out;
  for (const sim::ShellLandmark& t : truth) {
    const auto& face = fitted.content.landmarks.face;
    Eigen::Vector3f at;
    if (t.name == "nose_tip") {
      at = fitted.content.landmarks.nose_tip;
    } else {
      const auto it = face.find(t.name);
      EXPECT_NE(it, face.end()) << t.name;
      if (it == face.end()) continue;
      at = it->second;
    }
    const double e = (at.cast<double>() - shell.to_scan(t.position_mm)).norm();
    out.push_back(e);
    by_name[t.name].push_back(e);
  }
  return out;
}

TEST(ContentFit, TheDefaultHeadCarriesItsLandmarksThroughGltf) {
  EXPECT_EQ(head().landmarks.face.size(), kFaceLandmarkCount - 1);  // all but the nose tip, kept apart
  for (const auto& [name, at] : head().landmarks.face) EXPECT_TRUE(face_landmark_from_name(name)) << name;
  HeadContent bad = head();
  bad.landmarks.face["ear_lobe_left"] = Eigen::Vector3f::Zero();
  const Status s = validate_content(bad);
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find("\"landmark.ear_lobe_left\" is not a face landmark"), std::string::npos) << s.error().message;
}

// The default head fitted to procedural heads of varied proportions (true geometry, in a
// placed frame): the face's landmarks land on the shell's own. Against the nose tip alone
// (the fit before landmarks), in the same run.
TEST(ContentFit, PutsTheFacesLandmarksOnTheShellsOwnOnVariedHeads) {
  std::vector<double> pinned_all, nose_only_all;
  std::map<std::string, std::vector<double>> pinned_by_name, nose_only_by_name;
  for (unsigned seed = 1; seed <= 6; ++seed) {
    const sim::FaceProportions proportions = sim::FaceProportions::varied(seed);
    const PlacedShell shell = placed(sim::procedural_head(proportions));
    const auto truth = sim::procedural_head_landmarks(proportions);
    auto pinned = fit_to_surface(head(), shell.mesh, shell.frame);
    ASSERT_TRUE(pinned) << pinned.error().message;
    EXPECT_EQ(pinned->report.landmarks_pinned, kFaceLandmarkCount) << "seed " << seed;
    FitOptions nose_only_options;
    nose_only_options.pin_landmarks = false;
    auto nose_only = fit_to_surface(head(), shell.mesh, shell.frame, nose_only_options);
    ASSERT_TRUE(nose_only) << nose_only.error().message;
    EXPECT_EQ(nose_only->report.landmarks_pinned, 0u);
    for (double e : landmark_errors(*pinned, shell, truth, pinned_by_name)) pinned_all.push_back(e);
    for (double e : landmark_errors(*nose_only, shell, truth, nose_only_by_name)) nose_only_all.push_back(e);
  }
  for (const auto& [name, e] : pinned_by_name) {
    std::cout << fmt::format("{:>20}: pinned median {:.2f} worst {:.2f} mm; nose tip alone median {:.2f} worst {:.2f} mm\n", name,
                             median(e), *std::max_element(e.begin(), e.end()), median(nose_only_by_name[name]),
                             *std::max_element(nose_only_by_name[name].begin(), nose_only_by_name[name].end()));
  }
  const double pinned_median = median(pinned_all), pinned_worst = *std::max_element(pinned_all.begin(), pinned_all.end());
  std::cout << fmt::format("all: pinned median {:.2f} worst {:.2f} mm; nose tip alone median {:.2f} worst {:.2f} mm\n", pinned_median,
                           pinned_worst, median(nose_only_all), *std::max_element(nose_only_all.begin(), nose_only_all.end()));
  EXPECT_LT(pinned_median, 3.0);
  EXPECT_LT(pinned_worst, 6.0);
  EXPECT_LT(pinned_median, median(nose_only_all));
}

}  // namespace
}  // namespace touchshell::render
