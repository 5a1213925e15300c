#include "shell_truth.h"

#include <fmt/format.h>

#include <algorithm>
#include <vector>

#include "commands.h"
#include "touchshell/devices/clock.h"
#include "touchshell/sim/rig.h"
#include "touchshell/sim/shells.h"
#include "touchshell/sim/truth.h"

namespace touchshell::cli {

Result<Rigid3d> true_gfx3_from_rig(const Board& board) {
  SteppedClock clock;
  auto rig = sim::Rig::create(board, clock);
  if (!rig) return rig.error();
  return (*rig)->truth().gfx3_from_rig();
}

nlohmann::json landmarks_against_the_shell(const Board& board, const Rigid3d& frame_from_rig,
                                           const std::function<std::optional<Eigen::Vector3d>(const std::string&)>& where) {
  const auto truth = sim::shell_landmarks(board.sim->shell);
  if (truth.empty()) return fmt::format("the sim has no landmarks for a {} shell", to_string(board.sim->shell.kind));
  nlohmann::json errors = nlohmann::json::object();
  std::vector<double> all;
  for (const sim::ShellLandmark& t : truth) {
    const auto at = where(t.name);
    if (!at) {
      errors[t.name] = nullptr;
      continue;
    }
    const double e = (*at - frame_from_rig * t.position_mm).norm();
    errors[t.name] = e;
    all.push_back(e);
  }
  nlohmann::json out = {{"error_mm", errors}, {"measures", "mm from the sim shell's true landmarks"}};
  if (!all.empty()) out["median_mm"] = median_of(all), out["worst_mm"] = *std::max_element(all.begin(), all.end());
  return out;
}

}  // namespace touchshell::cli
