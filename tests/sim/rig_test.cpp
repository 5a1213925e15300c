#include "touchshell/sim/rig.h"

#include <gtest/gtest.h>

#include <numeric>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "test_support.h"
#include "touchshell/core/ray_caster.h"
#include "touchshell/devices/ir_mode.h"

namespace touchshell::sim {
namespace {

// These throw on failure: gtest reports the exception as the test's failure.
Board sim_board() {
  auto board = load_board(testing::source_dir() / "board" / "sim" / "board.json");
  if (!board) throw std::runtime_error(board.error().message);
  return *board;
}

std::unique_ptr<Rig> make_rig(const Board& board, Clock& clock) {
  auto rig = Rig::create(board, clock);
  if (!rig) throw std::runtime_error(rig.error().message);
  return std::move(*rig);
}

void set_ir_mode(Rig& rig, bool ir) { ASSERT_TRUE(touchshell::set_ir_mode(rig.gpio_lines(), ir)); }

Scenario one_finger(Target at, double height_mm, ActorKind kind = ActorKind::finger) {
  Scenario s;
  s.actors.push_back({"f", kind, false, {{0.0, at, height_mm}, {1.0, std::nullopt, std::nullopt}}});
  return s;
}

// The camera sees the point: it projects into the image and nothing of the shell is nearer.
std::optional<Eigen::Vector2d> seen_at(const Truth& truth, const RayCaster& surface, size_t camera,
                                       const Eigen::Vector3d& point_rig) {
  const CameraTruth& c = truth.cameras()[camera];
  auto pixel = c.model.project(c.camera_from_rig * point_rig);
  if (!pixel || !c.model.contains(*pixel)) return std::nullopt;
  const Eigen::Vector3d centre = c.camera_from_rig.inverse().translation;
  const Eigen::Vector3d v = point_rig - centre;
  const RayHit hit = surface.cast(Ray{centre.cast<float>(), v.normalized().cast<float>()});
  if (!hit.hit || hit.distance < v.norm() - 0.5) return std::nullopt;
  return pixel;
}

// Frame with the scenario minus the same frame without it: the actor's light alone. The
// noise is a function of (seed, camera, sequence), so it cancels but for rounding.
cv::Mat actor_light(Rig& rig, const Scenario& scenario, size_t camera, Nanoseconds t, uint64_t sequence) {
  EXPECT_TRUE(rig.set_scenario(scenario, 0));
  cv::Mat with = rig.render(camera, t, sequence);
  EXPECT_TRUE(rig.set_scenario(Scenario{}, 0));
  cv::Mat without = rig.render(camera, t, sequence);
  cv::Mat diff;
  cv::subtract(with, without, diff, cv::noArray(), CV_32F);
  return diff;
}

TEST(Rig, ContactBlobCentroidLiesOnTheTrueContactPoint) {
  SteppedClock clock;
  const Board board = sim_board();
  auto rig = make_rig(board, clock);
  set_ir_mode(*rig, true);
  auto surface = RayCaster::create(rig->truth().surface_rig());
  ASSERT_TRUE(surface);
  size_t checked = 0;
  // Smooth parts of the face. On the lips the blob wraps around a 4 mm ridge and part of it
  // hides behind the ridge from some cameras, which moves the centroid by about 2 px: a real
  // effect that sensing meets, not an error of the simulator.
  for (const char* spot : {"left_cheek", "right_cheek", "forehead", "chin", "left_temple", "right_temple"}) {
    const Scenario scenario = one_finger(SpotTarget{spot}, 0.0);
    ASSERT_TRUE(rig->set_scenario(scenario, 0));
    const auto actors = rig->truth().actors_at(100'000'000);
    ASSERT_EQ(actors.size(), 1u);
    const Eigen::Vector3d contact = actors[0].contact_rig;
    for (size_t cam = 0; cam < rig->camera_count(); ++cam) {
      auto expected = seen_at(rig->truth(), *surface, cam, contact);
      if (!expected) continue;
      const cv::Mat light = actor_light(*rig, scenario, cam, 100'000'000, 6);
      double sum = 0, sx = 0, sy = 0;
      const int r = 30;
      for (int y = std::max(0, int(expected->y()) - r); y <= std::min(light.rows - 1, int(expected->y()) + r); ++y) {
        for (int x = std::max(0, int(expected->x()) - r); x <= std::min(light.cols - 1, int(expected->x()) + r); ++x) {
          const float v = light.at<float>(y, x);
          if (v > 2) sum += v, sx += v * x, sy += v * y;  // above the rounding noise
        }
      }
      ASSERT_GT(sum, 0) << spot << " in camera " << cam;
      const Eigen::Vector2d centroid(sx / sum, sy / sum);
      // Comparing in the image is the same as unprojecting the centroid: within 1 px of the
      // true point's projection means its ray passes within 1 px of the point.
      EXPECT_LT((centroid - *expected).norm(), 1.0) << spot << " in camera " << cam
                                                    << ": centroid " << centroid.transpose()
                                                    << ", truth " << expected->transpose();
      ++checked;
    }
  }
  EXPECT_GE(checked, 18u);  // most spots are seen by most cameras
}

// The peak of the actor's light: the mean of the 9 brightest pixels, which averages the
// rounding of the 8-bit frames.
double peak(const cv::Mat& light) {
  std::vector<float> values(light.begin<float>(), light.end<float>());
  std::partial_sort(values.begin(), values.begin() + 9, values.end(), std::greater<>());
  return std::accumulate(values.begin(), values.begin() + 9, 0.0) / 9;
}

TEST(Rig, HoveringFingerIsFainterAndWiderTheHigherItIs) {
  SteppedClock clock;
  auto rig = make_rig(sim_board(), clock);
  set_ir_mode(*rig, true);
  std::vector<double> peaks;
  std::vector<int> areas;
  for (double h : {0.0, 2.0, 4.0, 6.0, 8.0, 10.0, 14.0, 20.0}) {
    const cv::Mat light = actor_light(*rig, one_finger(SpotTarget{"left_cheek"}, h), 0, 100'000'000, 3);
    peaks.push_back(peak(light));
    // Width: the area above half the peak grows as the spot spreads.
    areas.push_back(cv::countNonZero(light > peaks.back() / 2));
  }
  EXPECT_GT(peaks[0], 60);  // a clear, bright contact ...
  EXPECT_LT(peaks[0], 200);  // ... that does not saturate over the IR background
  EXPECT_LE(peaks[5], peaks[0] / 3) << "10 mm hover against contact";
  for (size_t i = 1; i < peaks.size(); ++i) {
    EXPECT_LT(peaks[i], peaks[i - 1]) << "height step " << i;
    EXPECT_GE(areas[i], areas[i - 1]) << "height step " << i;
  }
  EXPECT_GT(areas[5], 2 * areas[0]);
}

TEST(Rig, PalmAndGloveAreFainterThanABareFingertip) {
  SteppedClock clock;
  auto rig = make_rig(sim_board(), clock);
  set_ir_mode(*rig, true);
  const double finger = peak(actor_light(*rig, one_finger(SpotTarget{"forehead"}, 0), 0, 1000, 1));
  Scenario glove = one_finger(SpotTarget{"forehead"}, 0);
  glove.actors[0].glove = true;
  const double gloved = peak(actor_light(*rig, glove, 0, 1000, 1));
  const cv::Mat palm = actor_light(*rig, one_finger(SpotTarget{"forehead"}, 20, ActorKind::palm), 0, 1000, 1);
  EXPECT_LT(gloved, 0.6 * finger);
  EXPECT_LT(peak(palm), finger / 3);  // faint ...
  EXPECT_GT(cv::countNonZero(palm > 3), 20 * cv::countNonZero(actor_light(*rig, one_finger(SpotTarget{"forehead"}, 0), 0, 1000, 1) > finger / 2));  // ... and large
}

class DisplayLatency : public ::testing::TestWithParam<int> {};
INSTANTIATE_TEST_SUITE_P(Frames, DisplayLatency, ::testing::Values(1, 2, 4));

TEST_P(DisplayLatency, PatternAppearsExactlyThatManyFramesLater) {
  Board board = sim_board();
  board.sim->projector.latency_frames = GetParam();
  SteppedClock clock;
  auto rig = make_rig(board, clock);
  set_ir_mode(*rig, false);
  CameraSource& camera = rig->camera(0);
  ASSERT_TRUE(camera.start());
  const cv::Mat white(1080, 1920, CV_8UC1, cv::Scalar(255));
  auto mean_of = [](const cv::Mat& m) { return cv::mean(m)[0]; };
  for (int k = 0; k < 3; ++k) ASSERT_TRUE(camera.next_frame());
  ASSERT_TRUE(rig->projector().show(white));  // right after frame 2
  for (int k = 1; k <= GetParam() + 2; ++k) {
    auto frame = camera.next_frame();
    ASSERT_TRUE(frame);
    EXPECT_EQ(frame->sequence, static_cast<uint64_t>(2 + k));
    if (k < GetParam()) {
      EXPECT_LT(mean_of(frame->image), 10) << "frame " << k << " after show()";
    } else {
      EXPECT_GT(mean_of(frame->image), 40) << "frame " << k << " after show()";
    }
  }
}

TEST(Rig, IrFilterLineChangesWhatTheCameraSees) {
  SteppedClock clock;
  auto rig = make_rig(sim_board(), clock);
  set_ir_mode(*rig, false);
  ASSERT_TRUE(rig->projector().show(cv::Mat(1080, 1920, CV_8UC1, cv::Scalar(255))));
  clock.advance(1'000'000'000);
  const double open = cv::mean(rig->render(0, clock.now(), 1))[0];
  const double other_open = cv::mean(rig->render(1, clock.now(), 1))[0];
  ASSERT_TRUE(rig->gpio("ir_filter_0")->set_active(true));
  const double filtered = cv::mean(rig->render(0, clock.now(), 1))[0];
  EXPECT_LT(filtered, open / 10) << "the IR-pass filter blocks the projector's visible light";
  EXPECT_EQ(cv::mean(rig->render(1, clock.now(), 1))[0], other_open) << "camera 1's filter did not move";
}

TEST(Rig, IlluminatorsLightTheShellUnevenly) {
  SteppedClock clock;
  auto rig = make_rig(sim_board(), clock);
  set_ir_mode(*rig, true);
  cv::Mat frame = rig->render(0, 0, 0);
  cv::Mat smooth;
  cv::GaussianBlur(frame, smooth, cv::Size(0, 0), 4);
  double lo = 255, hi = 0;
  for (int y = 140; y < 340; ++y) {
    for (int x = 220; x < 420; ++x) {  // the middle of the face
      lo = std::min(lo, double(smooth.at<uint8_t>(y, x)));
      hi = std::max(hi, double(smooth.at<uint8_t>(y, x)));
    }
  }
  EXPECT_GT(hi, 1.3 * lo) << "hot spots make the IR background non-uniform";
  set_ir_mode(*rig, false);
  EXPECT_LT(cv::mean(rig->render(0, 0, 0))[0], 3) << "lights off, nothing projected: dark";
}

TEST(Rig, NoiseHasTheBoardsReadAndShotNoise) {
  SteppedClock clock;
  const Board board = sim_board();
  auto rig = make_rig(board, clock);
  set_ir_mode(*rig, true);
  const cv::Mat a = rig->render(0, 0, 1), b = rig->render(0, 0, 2);
  // Two frames of the same still scene differ by noise alone: per pixel, sqrt(2) sigma(s).
  double sum2 = 0, expected2 = 0;
  size_t n = 0;
  for (int y = 200; y < 280; ++y) {
    for (int x = 280; x < 360; ++x) {
      const double s = (a.at<uint8_t>(y, x) + b.at<uint8_t>(y, x)) / 2.0;
      const double d = double(a.at<uint8_t>(y, x)) - b.at<uint8_t>(y, x);
      sum2 += d * d;
      // read^2 + shot^2 * 255 * s, plus the rounding to 8 bits (1/12 per frame).
      expected2 += 2 * (std::pow(board.sim->noise.read_noise_dn, 2) + std::pow(board.sim->noise.shot_noise, 2) * 255 * s + 1.0 / 12);
      ++n;
    }
  }
  EXPECT_NEAR(std::sqrt(sum2 / n) / std::sqrt(expected2 / n), 1.0, 0.1);
}

TEST(Rig, SameSeedGivesIdenticalBytesAndAnotherSeedDoesNot) {
  Board board = sim_board();
  SteppedClock clock_a, clock_b;
  auto a = make_rig(board, clock_a), b = make_rig(board, clock_b);
  board.sim->seed = 99;
  SteppedClock clock_c;
  auto c = make_rig(board, clock_c);
  Scenario scenario;
  scenario.actors.push_back({"f", ActorKind::finger, false,
                             {{0, SpotTarget{"chin"}, 0.0}, {0.5, SpotTarget{"left_cheek"}, 3.0}}});
  for (Rig* rig : {a.get(), b.get(), c.get()}) {
    set_ir_mode(*rig, true);
    ASSERT_TRUE(rig->set_scenario(scenario, 0));
  }
  for (size_t cam = 0; cam < a->camera_count(); ++cam) {
    const cv::Mat fa = a->render(cam, 200'000'000, 12), fb = b->render(cam, 200'000'000, 12);
    EXPECT_EQ(cv::norm(fa, fb, cv::NORM_INF), 0) << "camera " << cam;
    EXPECT_GT(cv::norm(fa, c->render(cam, 200'000'000, 12), cv::NORM_L1), 0) << "camera " << cam;
    EXPECT_GT(cv::norm(fa, a->render(cam, 200'000'000, 13), cv::NORM_L1), 0) << "frames differ in noise";
  }
}

TEST(Rig, MostOfTheFaceIsSeenByAtLeastTwoCameras) {
  SteppedClock clock;
  auto rig = make_rig(sim_board(), clock);
  const TriangleMesh& shell = rig->truth().surface_rig();
  auto surface = RayCaster::create(shell);
  ASSERT_TRUE(surface);
  size_t face = 0, twice = 0;
  for (size_t v = 0; v < shell.positions.size(); v += 7) {
    const Eigen::Vector3d p = shell.positions[v].cast<double>();
    if (p.z() < 40) continue;  // the face, not the rim that curves back toward the rig
    ++face;
    int seen = 0;
    for (size_t cam = 0; cam < rig->camera_count(); ++cam) seen += seen_at(rig->truth(), *surface, cam, p) ? 1 : 0;
    twice += seen >= 2 ? 1 : 0;
  }
  EXPECT_GT(double(twice) / face, 0.9) << twice << " of " << face;
}

TEST(Rig, CamerasDeliverFramesAtTheirRateWithTimestamps) {
  SteppedClock clock(123);
  auto rig = make_rig(sim_board(), clock);
  CameraSource& camera = rig->camera(2);
  EXPECT_FALSE(camera.next_frame()) << "not started";
  ASSERT_TRUE(camera.start());
  auto first = camera.next_frame();
  auto second = camera.next_frame();
  ASSERT_TRUE(first && second);
  EXPECT_EQ(second->timestamp - first->timestamp, period_of(60));
  EXPECT_EQ(second->sequence, first->sequence + 1);
  EXPECT_EQ(first->image.type(), CV_8UC1);
  EXPECT_EQ(first->image.size(), cv::Size(640, 480));
}

TEST(Rig, ASlowReaderLosesFramesAsWithARealCamera) {
  SteppedClock clock;
  auto rig = make_rig(sim_board(), clock);
  CameraSource& camera = rig->camera(0);
  ASSERT_TRUE(camera.start());
  auto first = camera.next_frame();
  ASSERT_TRUE(first);
  clock.advance(5 * period_of(60));  // the reader was busy for five frame periods
  auto next = camera.next_frame();
  ASSERT_TRUE(next);
  EXPECT_EQ(next->sequence, first->sequence + 5);
  EXPECT_EQ(next->timestamp, first->timestamp + 5 * period_of(60));
}

TEST(Rig, CheckerboardJigIsADeviceLikeAnyOther) {
  SteppedClock clock;
  const Board board = sim_board();
  auto rig = make_rig(board, clock);
  CheckerboardJig& jig = rig->checkerboard_jig();
  EXPECT_EQ(jig.pose_count(), board.sim->jig.views);
  EXPECT_EQ(jig.spec().squares_x, board.sim->jig.board.squares_x);
  EXPECT_EQ(jig.spec().square_mm, board.sim->jig.board.square_mm);
  const double shell = cv::mean(rig->render(0, 0, 0))[0];
  ASSERT_TRUE(jig.present(0));
  const double bench = cv::mean(rig->render(0, 0, 0))[0];
  EXPECT_GT(bench, shell + 5) << "the lit board replaces the dark shell";
  ASSERT_TRUE(jig.remove());
  EXPECT_EQ(cv::mean(rig->render(0, 0, 0))[0], shell);
  EXPECT_FALSE(jig.present(jig.pose_count()));
}

// A camera's controls change what it sees: half the exposure, half the light; twice the
// gain, twice. The jig is a device the board has (DeviceSet::calibration_jig()).
TEST(Rig, CameraControlsSetExposureAndGain) {
  SteppedClock clock;
  auto rig = make_rig(sim_board(), clock);
  EXPECT_EQ(rig->calibration_jig(), &rig->checkerboard_jig());
  set_ir_mode(*rig, false);
  ASSERT_TRUE(rig->projector().show(cv::Mat(1080, 1920, CV_8UC1, cv::Scalar(160))));
  clock.advance(1'000'000'000);
  const double at_8ms = cv::mean(rig->render(0, clock.now(), 1))[0];
  const double other = cv::mean(rig->render(1, clock.now(), 1))[0];
  auto set = rig->camera(0).set_controls({4000, std::nullopt});
  ASSERT_TRUE(set);
  EXPECT_DOUBLE_EQ(set->exposure_us, 4000);
  EXPECT_DOUBLE_EQ(*set->gain, 1.0) << "the board's sim gain, unchanged";
  const double at_4ms = cv::mean(rig->render(0, clock.now(), 1))[0];
  EXPECT_NEAR(at_4ms, at_8ms / 2, 0.05 * at_8ms);
  ASSERT_TRUE(rig->camera(0).set_controls({4000, 2.0}));
  EXPECT_NEAR(cv::mean(rig->render(0, clock.now(), 1))[0], at_8ms, 0.05 * at_8ms);
  EXPECT_EQ(cv::mean(rig->render(1, clock.now(), 1))[0], other) << "camera 1 kept its own";
  auto clamped = rig->camera(0).set_controls({5'000'000'000.0, 100.0});
  ASSERT_TRUE(clamped);
  EXPECT_DOUBLE_EQ(clamped->exposure_us, 1'000'000) << "the sim's range: at most 1000 ms";
  EXPECT_DOUBLE_EQ(*clamped->gain, 64);
}

// The projector's pictures as cameras rendering behind the clock see them: each time sees
// the picture that showed then, also once newer pictures were lit and the older ones' light
// let go (the rig keeps only the newest few lit).
TEST(Rig, ACameraRenderingBehindTheClockSeesThePictureThatShowedThen) {
  SteppedClock clock;
  auto rig = make_rig(sim_board(), clock);
  set_ir_mode(*rig, false);
  constexpr Nanoseconds kFrame = 16'666'667;  // board/sim: 60 Hz, pictures on the shell 2 frames late
  const Nanoseconds latency = 2 * kFrame;
  std::vector<Nanoseconds> on_shell;
  uint64_t sequence = 0;
  auto seen = [&](size_t picture) { return cv::mean(rig->render(0, on_shell[picture] + kFrame / 2, ++sequence))[0]; };
  for (int i = 0; i < 12; ++i) {
    on_shell.push_back(clock.now() + latency);
    ASSERT_TRUE(rig->projector().show(cv::Mat(1080, 1920, CV_8UC1, cv::Scalar(i % 2 ? 230 : 30))));
    clock.advance(kFrame);
    if (i >= 2) seen(static_cast<size_t>(i - 2));  // lit as they reach the shell, as in training
  }
  const double dark = seen(10), bright = seen(11);
  ASSERT_GT(bright, dark + 20) << "the two pictures look alike to camera 0";
  for (int picture = 11; picture >= 0; --picture) {  // newest first: the older ones are lit again
    EXPECT_NEAR(seen(static_cast<size_t>(picture)), picture % 2 ? bright : dark, 0.1 * (bright - dark))
        << "picture " << picture << ", shown " << 11 - picture << " frames before the last";
  }
}

TEST(Rig, ProjectorRejectsAnImageOfTheWrongSize) {
  SteppedClock clock;
  auto rig = make_rig(sim_board(), clock);
  auto status = rig->projector().show(cv::Mat(480, 640, CV_8UC1, cv::Scalar(0)));
  ASSERT_FALSE(status);
  EXPECT_NE(status.error().message.find("projector proj0: image is 640x480, expected 1920x1080"), std::string::npos);
}

TEST(Rig, ScenarioWithAnUnknownSpotIsRefused) {
  SteppedClock clock;
  auto rig = make_rig(sim_board(), clock);
  auto status = rig->set_scenario(one_finger(SpotTarget{"elbow"}, 0), 0);
  ASSERT_FALSE(status);
  EXPECT_NE(status.error().message.find("unknown spot \"elbow\""), std::string::npos) << status.error().message;
}

TEST(Rig, JigCornersAreFoundWhereTheTruthPutsThem) {
  SteppedClock clock;
  auto rig = make_rig(sim_board(), clock);
  const JigTruth& jig = rig->truth().jig();
  const cv::Size pattern(jig.squares_x - 1, jig.squares_y - 1);
  size_t views_checked = 0;
  double worst = 0, sum2 = 0;
  size_t count = 0;
  for (int view = 0; view < 6; ++view) {
    ASSERT_TRUE(rig->show_jig(view));
    for (size_t cam = 0; cam < rig->camera_count(); ++cam) {
      const cv::Mat image = rig->render(cam, 0, static_cast<uint64_t>(view));
      std::vector<cv::Point2f> found;
      if (!cv::findChessboardCorners(image, pattern, found)) continue;
      cv::cornerSubPix(image, found, cv::Size(5, 5), cv::Size(-1, -1),
                       cv::TermCriteria(cv::TermCriteria::EPS | cv::TermCriteria::COUNT, 50, 1e-4));
      const CameraTruth& c = rig->truth().cameras()[cam];
      const auto corners = jig.corners_board();
      // OpenCV may list the corners from either end.
      std::vector<double> forward, backward;
      for (size_t k = 0; k < corners.size(); ++k) {
        auto p = c.model.project(c.camera_from_rig * (jig.rig_from_board[view] * corners[k]));
        ASSERT_TRUE(p);
        forward.push_back((Eigen::Vector2d(found[k].x, found[k].y) - *p).norm());
        const auto& q = found[corners.size() - 1 - k];
        backward.push_back((Eigen::Vector2d(q.x, q.y) - *p).norm());
      }
      const auto& errors = std::accumulate(forward.begin(), forward.end(), 0.0) <
                                   std::accumulate(backward.begin(), backward.end(), 0.0)
                               ? forward
                               : backward;
      for (double e : errors) {
        worst = std::max(worst, e);
        sum2 += e * e;
        ++count;
      }
      ++views_checked;
    }
  }
  EXPECT_GE(views_checked, 12u);
  // Sub-pixel corners on the 4x4-supersampled, noisy board land within a fraction of a pixel
  // of the truth: the RMS well below calibration's 0.3 px target, so that target measures
  // the calibration and not the simulator.
  EXPECT_LT(std::sqrt(sum2 / count), 0.12);
  EXPECT_LT(worst, 0.4);
  ASSERT_TRUE(rig->show_jig(std::nullopt));
  EXPECT_FALSE(rig->show_jig(999));
}

TEST(Rig, NeedsASimBoard) {
  Board board = sim_board();
  board.sim.reset();
  SteppedClock clock;
  auto rig = Rig::create(board, clock);
  ASSERT_FALSE(rig);
  EXPECT_NE(rig.error().message.find("not a simulated board"), std::string::npos);
}

}  // namespace
}  // namespace touchshell::sim
