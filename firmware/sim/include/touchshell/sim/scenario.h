#pragma once
// Scripted scenarios: fingers and palms over time, for the simulated IR cameras. The file
// format is documented in docs/scenario.md.

#include <nlohmann/json_fwd.hpp>

#include <Eigen/Core>
#include <filesystem>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "touchshell/core/result.h"
#include "touchshell/devices/clock.h"

namespace touchshell::sim {

enum class ActorKind { finger, palm };

// Where a key puts the actor, before it is placed on the surface.
struct SpotTarget { std::string name; };
struct Pro2Target { Eigen::Vector2d uv; };  // a projector pixel: the surface point it lights
struct RigTarget { Eigen::Vector3d point_mm; };  // a rig-frame point, moved onto the surface
using Target = std::variant<SpotTarget, Pro2Target, RigTarget>;

struct Key {
  double t_s = 0;
  std::optional<Target> at;         // empty: stay where the previous key was
  std::optional<double> height_mm;  // empty: keep the previous height
};

struct Actor {
  std::string name;
  ActorKind kind = ActorKind::finger;
  bool glove = false;  // a nitrile glove reflects less IR than skin
  std::vector<Key> keys;  // sorted by time; the actor exists from the first to the last key
};

struct Scenario {
  uint64_t seed = 0;
  std::vector<Actor> actors;
  double duration_s() const;
};

Result<Scenario> parse_scenario(const nlohmann::json& document, const std::string& source);
Result<Scenario> load_scenario(const std::filesystem::path& path);

}  // namespace touchshell::sim
