#pragma once
// The sim shell's true landmarks against where a command found or put them, for `content
// landmarks --board` and `content fit --board`: evaluation only (it reads the sim's truth).

#include <Eigen/Core>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "touchshell/core/board.h"
#include "touchshell/core/result.h"
#include "touchshell/core/rigid_transform.h"

namespace touchshell::cli {

// GFX3 from the rig frame on a sim board, as its true camera 0 has it.
Result<Rigid3d> true_gfx3_from_rig(const Board& board);

// Each of the board shell's true landmarks (through `frame_from_rig`) against `where(name)`:
// {"error_mm": {name: mm or null where `where` has none}, "median_mm", "worst_mm",
// "measures"}, or a sentence when the sim has no landmarks for the shell.
nlohmann::json landmarks_against_the_shell(const Board& board, const Rigid3d& frame_from_rig,
                                           const std::function<std::optional<Eigen::Vector3d>(const std::string&)>& where);

}  // namespace touchshell::cli
