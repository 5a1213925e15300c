#include "touchshell/sim/jig_script.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace touchshell::sim {

JigScript::JigScript(std::vector<Rigid3d> poses, JigScriptOptions options) : options_(options) {
  // The edge holds go round the four sides in turn: +x, +y, -x, -y.
  const Eigen::Vector3d sides[] = {Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(), -Eigen::Vector3d::UnitX(),
                                   -Eigen::Vector3d::UnitY()};
  int edges = 0;
  for (size_t i = 0; i < poses.size(); ++i) {
    stops_.push_back({poses[i], false, static_cast<int>(i)});
    if (options_.edge_every > 0 && (i + 1) % static_cast<size_t>(options_.edge_every) == 0) {
      const Eigen::Vector3d shift = options_.edge_shift_mm * sides[edges++ % 4];
      stops_.push_back({Rigid3d(poses[i].rotation, poses[i].translation + shift), true, static_cast<int>(i)});
    }
  }
}

// A person never holds the same pose twice: each pass after the first is turned by a few
// degrees and moved by a few millimetres, differently each time.
Rigid3d JigScript::pass_offset(Nanoseconds pass) const {
  if (pass <= 0) return {};
  const double p = static_cast<double>(pass);
  const double deg = std::numbers::pi / 180;
  const Eigen::Vector3d axis = Eigen::Vector3d(std::cos(2.4 * p), std::sin(2.4 * p), 0.5 * std::cos(1.3 * p)).normalized();
  const Eigen::Vector3d shift(options_.pass_shift_mm * std::cos(1.7 * p), options_.pass_shift_mm * std::sin(1.7 * p),
                              0.5 * options_.pass_shift_mm * std::sin(0.9 * p));
  return Rigid3d(Eigen::Quaterniond(Eigen::AngleAxisd(options_.pass_turn_deg * deg, axis)), shift);
}

Nanoseconds JigScript::period() const {
  return static_cast<Nanoseconds>(stops_.size()) * (options_.hold + options_.move);
}

JigScriptState JigScript::at(Nanoseconds since_start) const {
  if (stops_.empty()) return {};
  const Nanoseconds step = options_.hold + options_.move;
  const Nanoseconds pass = std::max<Nanoseconds>(0, since_start) / period();
  const Nanoseconds t = std::max<Nanoseconds>(0, since_start) % period();
  const size_t k = static_cast<size_t>(t / step);
  // Offsets apply about the board's own origin: the pose a pass holds is stop * offset.
  const Rigid3d offset = pass_offset(pass);
  const Nanoseconds into = t - static_cast<Nanoseconds>(k) * step;
  const Stop& to = stops_[k];
  JigScriptState s;
  s.pose = to.pose;
  if (into >= options_.move) {
    // Holding: a tremor of a few hertz, along two directions at once, as a hand shakes.
    const double seconds = static_cast<double>(into) / kNanosecondsPerSecond;
    const double w = 2 * std::numbers::pi;
    const Eigen::Vector3d tremor(std::sin(w * 4.1 * seconds), std::sin(w * 5.3 * seconds + 1.0), 0.5 * std::sin(w * 3.7 * seconds));
    const Rigid3d held = to.rig_from_board * offset;
    s.rig_from_board = Rigid3d(held.rotation, held.translation + options_.tremor_mm * tremor);
    s.held = true;
    s.edge = to.edge;
    return s;
  }
  // Moving from the previous stop (the last one, for the first), easing in and out.
  const Stop& from_stop = stops_[(k + stops_.size() - 1) % stops_.size()];
  const Rigid3d from = from_stop.rig_from_board * (k == 0 ? pass_offset(pass - 1) : offset);
  const Rigid3d target = to.rig_from_board * offset;
  const double u = static_cast<double>(into) / static_cast<double>(std::max<Nanoseconds>(1, options_.move));
  const double eased = u * u * (3 - 2 * u);
  s.rig_from_board = Rigid3d(from.rotation.slerp(eased, target.rotation), (1 - eased) * from.translation + eased * target.translation);
  return s;
}

}  // namespace touchshell::sim
