#include <fmt/format.h>
#include <gpiod.h>

#include <cerrno>
#include <cstring>

#include "touchshell/hw/gpiod_line.h"

namespace touchshell::hw {
namespace {

std::string where(const GpioLineConfig& c) { return fmt::format("gpio {} ({} line {})", c.role, c.chip, c.line); }

class GpiodLine final : public GpioLine {
 public:
  GpiodLine(GpioLineConfig config, gpiod_chip* chip, gpiod_line* line, GpioDirection direction)
      : config_(std::move(config)), chip_(chip), line_(line), direction_(direction) {}
  ~GpiodLine() override {
    if (direction_ == GpioDirection::output) gpiod_line_set_value(line_, 0);  // the safe level
    gpiod_line_release(line_);
    gpiod_chip_close(chip_);
  }
  const std::string& role() const override { return config_.role; }
  Status set_active(bool active) override {
    if (direction_ != GpioDirection::output) return make_error(where(config_) + ": is an input");
    if (gpiod_line_set_value(line_, active ? 1 : 0) != 0) {
      return make_error(fmt::format("{}: setting it {}: {}", where(config_), active ? "active" : "inactive", std::strerror(errno)));
    }
    return {};
  }
  Result<bool> is_active() const override {
    const int value = gpiod_line_get_value(line_);
    if (value < 0) return make_error(fmt::format("{}: reading it: {}", where(config_), std::strerror(errno)));
    return value == 1;
  }
  bool has_edge_events() const override { return direction_ == GpioDirection::input_with_edges; }
  std::vector<GpioEdge> take_edges() override {
    std::vector<GpioEdge> edges;
    if (direction_ != GpioDirection::input_with_edges) return edges;
    const timespec no_wait{0, 0};
    while (gpiod_line_event_wait(line_, &no_wait) == 1) {
      gpiod_line_event event{};
      if (gpiod_line_event_read(line_, &event) != 0) break;
      edges.push_back({static_cast<Nanoseconds>(event.ts.tv_sec) * kNanosecondsPerSecond + event.ts.tv_nsec,
                       event.event_type == GPIOD_LINE_EVENT_RISING_EDGE});
    }
    return edges;
  }

 private:
  GpioLineConfig config_;
  gpiod_chip* chip_;
  gpiod_line* line_;
  GpioDirection direction_;
};

}  // namespace

Result<std::unique_ptr<GpioLine>> open_gpiod_line(const GpioLineConfig& config, const std::string& consumer) {
  // gpiod_chip_open_lookup takes a name (gpiochip0), a path, a label or a number.
  gpiod_chip* chip = gpiod_chip_open_lookup(config.chip.c_str());
  if (chip == nullptr) {
    return make_error(fmt::format("{}: cannot open the chip: {} (gpiodetect lists the chips)", where(config), std::strerror(errno)));
  }
  gpiod_line* line = gpiod_chip_get_line(chip, static_cast<unsigned>(config.line));
  if (line == nullptr) {
    const int error = errno;
    gpiod_chip_close(chip);
    return make_error(fmt::format("{}: the chip has no such line ({}; gpioinfo {} lists them)", where(config), std::strerror(error), config.chip));
  }
  const int flags = config.active_low ? GPIOD_LINE_REQUEST_FLAG_ACTIVE_LOW : 0;
  const GpioDirection direction = direction_for_role(config.role);
  const int requested = direction == GpioDirection::output
                            ? gpiod_line_request_output_flags(line, consumer.c_str(), flags, 0)
                            : gpiod_line_request_both_edges_events_flags(line, consumer.c_str(), flags);
  if (requested != 0) {
    const int error = errno;
    gpiod_chip_close(chip);
    return make_error(fmt::format("{}: cannot request it: {}{}", where(config), std::strerror(error),
                                  error == EBUSY ? " (another program holds it: gpioinfo shows which)" : ""));
  }
  return std::unique_ptr<GpioLine>(std::make_unique<GpiodLine>(config, chip, line, direction));
}

}  // namespace touchshell::hw
