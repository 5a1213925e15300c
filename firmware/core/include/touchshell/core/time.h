#pragma once
// Time in the whole project: steady-clock nanoseconds (DESIGN.md §2). The clocks themselves
// are devices (devices/clock.h); the type is here so that every layer can name it.

#include <cstdint>

namespace touchshell {

using Nanoseconds = int64_t;
inline constexpr Nanoseconds kNanosecondsPerSecond = 1'000'000'000;

}  // namespace touchshell
