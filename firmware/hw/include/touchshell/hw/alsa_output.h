#pragma once
// The speaker through ALSA: 16-bit mono at the utterance's rate on a PCM by name ("default",
// "plughw:CARD=Device", "hdmi:CARD=vc4hdmi0,DEV=0"; `aplay -L` lists them). Playing is on its
// own thread, so that the caller (the patient, on the main loop) never waits for the sound: a
// new utterance replaces one that is still waiting, and one that is playing is cut off, as a
// person stops mid-word to answer a new touch. An underrun is recovered and the rest plays.

#include <memory>
#include <span>
#include <string>

#include "touchshell/core/result.h"

namespace touchshell::hw {

class AlsaOutput {
 public:
  // Opens the PCM now, so that a wrong name is an error at start, not at the first word.
  static Result<std::unique_ptr<AlsaOutput>> open(const std::string& device);
  virtual ~AlsaOutput() = default;
  // Queues the samples and returns at once. Errors come from the playing thread's last try.
  virtual Status play(std::span<const int16_t> pcm, int sample_rate) = 0;
};

}  // namespace touchshell::hw
