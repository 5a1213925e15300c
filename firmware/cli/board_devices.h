#pragma once
// The devices of any board for the commands that use them (app::open_board_devices makes
// them: the simulated rig, or the real or replayed devices of firmware/hw). The commands
// that calibrate include this and no simulator header; those that play scenarios on the rig
// include touchshell/sim/rig.h themselves.

#include "touchshell/app/board_device_set.h"
#include "touchshell/core/board.h"

namespace touchshell::cli {

// The devices, and the simulated rig behind them on a sim board (null otherwise).
using CaptureDevices = app::OpenedDevices;

// What the command does with the projector: `none` keeps a KMS display as it is (an
// offscreen projector of its size stands in: sense and record project nothing); `patterns`
// opens it (the scan shows its patterns there).
enum class ProjectorUse { none, patterns };

// `clock` is the rig's clock on a sim board (real devices have their own steady clock). The
// GPIO lines are left as they open.
Result<CaptureDevices> open_board_devices(const Board& board, Clock& clock, ProjectorUse projector);

// The same for sensing: the projector unused, IR mode on, the cameras' sensing profile set.
Result<CaptureDevices> open_capture_devices(const Board& board, Clock& clock);

}  // namespace touchshell::cli
