#pragma once
// The camera trigger on a Linux PWM channel, through sysfs (/sys/class/pwm/pwmchipN/pwmM):
// the pulse train is timed by the PWM hardware, so every period is the same length and the
// cameras' exposures start together on each rising edge. The channel is exported when it is
// not yet; the service needs write access to the chip's files (a udev rule, and a
// ReadWritePaths= drop-in for the unit, which protects /sys: board/README.md, camera_trigger).
// Tests drive it against a folder laid out like sysfs.

#include <chrono>
#include <filesystem>
#include <string>

#include "touchshell/devices/camera_trigger.h"

namespace touchshell::hw {

// The chip's folder for a board's camera_trigger.chip: pwmchipN is under /sys/class/pwm; a
// path is taken as it is. Pure.
std::filesystem::path pwm_chip_folder(const std::string& chip);

// What the channel's period and duty_cycle files take for a rate and a pulse width; an
// error when the pulse does not fit in the period. Pure.
struct PwmSettings {
  int64_t period_ns = 0, duty_ns = 0;
};
Result<PwmSettings> pwm_settings(double hz, Nanoseconds pulse);

struct PwmTriggerOptions {
  std::string name = "camera_trigger";
  std::filesystem::path chip;  // the chip's folder
  int channel = 0;
  // How long the channel's folder may take to appear after the export (udev sets its
  // permissions then).
  std::chrono::milliseconds export_wait{1000};
};

class PwmTrigger final : public CameraTrigger {
 public:
  explicit PwmTrigger(PwmTriggerOptions options) : options_(std::move(options)) {}
  ~PwmTrigger() override { stop(); }
  PwmTrigger(const PwmTrigger&) = delete;
  PwmTrigger& operator=(const PwmTrigger&) = delete;

  const std::string& name() const override { return options_.name; }
  Status start(double hz, Nanoseconds pulse) override;
  void stop() override;  // a failure is logged: the pulse may go on, nothing else breaks
  bool running() const override { return running_; }

 private:
  std::filesystem::path channel_folder() const;
  Status write(const std::filesystem::path& file, const std::string& value) const;

  PwmTriggerOptions options_;
  bool running_ = false;
};

}  // namespace touchshell::hw
