// The scripted person of the simulated bench: holds, moves, edge holds and the loop.
#include "touchshell/sim/jig_script.h"

#include <gtest/gtest.h>

namespace touchshell::sim {
namespace {

constexpr Nanoseconds kMs = 1'000'000;

std::vector<Rigid3d> three_poses() {
  return {Rigid3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, 50)),
          Rigid3d(Eigen::Quaterniond(Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitY())), Eigen::Vector3d(20, 0, 60)),
          Rigid3d(Eigen::Quaterniond(Eigen::AngleAxisd(-0.3, Eigen::Vector3d::UnitX())), Eigen::Vector3d(-10, 15, 40))};
}

TEST(JigScript, HoldsEachPoseStillButForTheTremorAndMovesSmoothlyBetween) {
  JigScriptOptions o;
  o.edge_every = 0;
  const JigScript script(three_poses(), o);
  EXPECT_EQ(script.period(), 3 * (o.hold + o.move));
  // Pose 1 is held from move to move + hold into its step, within the tremor of where it is.
  const Nanoseconds step = o.hold + o.move;
  for (Nanoseconds t = step + o.move; t < 2 * step; t += 50 * kMs) {
    const JigScriptState s = script.at(t);
    EXPECT_TRUE(s.held);
    EXPECT_EQ(s.pose, 1);
    EXPECT_LE((s.rig_from_board.translation - three_poses()[1].translation).norm(), 1.5 * o.tremor_mm);
    EXPECT_LT(rotation_difference_deg(s.rig_from_board.rotation, three_poses()[1].rotation), 1e-9);
  }
  // Between: not held, and no jump from one 60 Hz frame to the next (at most 4 mm).
  double fastest = 0;
  for (Nanoseconds t = step; t < step + o.move; t += 16 * kMs) {
    EXPECT_FALSE(script.at(t).held);
    fastest = std::max(fastest, (script.at(t + 16 * kMs).rig_from_board.translation - script.at(t).rig_from_board.translation).norm());
  }
  EXPECT_GT(fastest, 0.5) << "it moves";
  EXPECT_LT(fastest, 4.0);
  // It starts again after the last pose: the first step moves from pose 2 to pose 0.
  const JigScriptState again = script.at(script.period() + o.move + 10 * kMs);
  EXPECT_EQ(again.pose, 0);
  EXPECT_EQ(script.at(-5 * kMs).pose, 0);
  // The second pass holds it a little differently (a person never repeats a pose), and
  // reaches it with no jump at the pass's start.
  EXPECT_NEAR(rotation_difference_deg(again.rig_from_board.rotation, three_poses()[0].rotation), o.pass_turn_deg, 0.01);
  for (Nanoseconds t = script.period() - o.hold; t < script.period() + o.move; t += 16 * kMs) {
    EXPECT_LT((script.at(t + 16 * kMs).rig_from_board.translation - script.at(t).rig_from_board.translation).norm(), 4.0) << t;
    EXPECT_LT(rotation_difference_deg(script.at(t + 16 * kMs).rig_from_board.rotation, script.at(t).rig_from_board.rotation), 2.0) << t;
  }
}

TEST(JigScript, AfterEveryFewPosesOneHoldIsPushedTowardAnEdge) {
  JigScriptOptions o;
  o.edge_every = 2;
  o.edge_shift_mm = 40;
  const JigScript script(three_poses(), o);
  const Nanoseconds step = o.hold + o.move;
  EXPECT_EQ(script.period(), 4 * step);  // poses 0, 1, the edge after 1, then 2
  const JigScriptState edge = script.at(2 * step + o.move + 100 * kMs);
  EXPECT_TRUE(edge.held && edge.edge);
  EXPECT_EQ(edge.pose, 1);
  EXPECT_NEAR((edge.rig_from_board.translation - three_poses()[1].translation).norm(), 40, 0.1);
  EXPECT_FALSE(script.at(step + o.move + 100 * kMs).edge);
}

TEST(JigScript, NoPosesMeansNoBoard) {
  const JigScript script({});
  EXPECT_FALSE(script.at(0).held);
  EXPECT_EQ(script.at(0).pose, -1);
}

}  // namespace
}  // namespace touchshell::sim
