#include "touchshell/hw/alsa_output.h"

#include <alsa/asoundlib.h>
#include <fmt/format.h>

#include <condition_variable>
#include <mutex>
#include <thread>
#include <vector>

#include "touchshell/core/log.h"

namespace touchshell::hw {
namespace {

spdlog::logger& logger() {
  static spdlog::logger& l = log::category("alsa");
  return l;
}

class AlsaPcmOutput final : public AlsaOutput {
 public:
  AlsaPcmOutput(std::string device, snd_pcm_t* pcm) : device_(std::move(device)), pcm_(pcm), thread_([this] { run(); }) {}
  ~AlsaPcmOutput() override {
    {
      std::lock_guard lock(mutex_);
      stopping_ = true;
    }
    wake_.notify_all();
    thread_.join();
    snd_pcm_close(pcm_);
  }
  Status play(std::span<const int16_t> pcm, int sample_rate) override {
    std::string error;
    {
      std::lock_guard lock(mutex_);
      error.swap(last_error_);
      pending_.assign(pcm.begin(), pcm.end());
      pending_rate_ = sample_rate;
      has_pending_ = true;
    }
    wake_.notify_all();
    if (!error.empty()) return make_error(error);
    return {};
  }

 private:
  void run() {
    for (;;) {
      std::vector<int16_t> samples;
      int rate = 0;
      {
        std::unique_lock lock(mutex_);
        wake_.wait(lock, [&] { return stopping_ || has_pending_; });
        if (stopping_) return;
        samples.swap(pending_);
        rate = pending_rate_;
        has_pending_ = false;
      }
      if (auto s = play_now(samples, rate); !s) {
        logger().error("{}", s.error().message);
        std::lock_guard lock(mutex_);
        last_error_ = s.error().message;
      }
    }
  }

  // Blocks while it plays; stops early when a new utterance or the end arrives.
  Status play_now(const std::vector<int16_t>& samples, int rate) {
    // 100 ms of latency: short enough for the lips to match, long enough not to underrun.
    int err = snd_pcm_set_params(pcm_, SND_PCM_FORMAT_S16_LE, SND_PCM_ACCESS_RW_INTERLEAVED, 1, static_cast<unsigned>(rate), 1, 100'000);
    if (err < 0) return make_error(fmt::format("audio {}: cannot play 16-bit mono at {} Hz: {}", device_, rate, snd_strerror(err)));
    size_t done = 0;
    const size_t chunk = static_cast<size_t>(rate) / 50;  // 20 ms at a time, to notice a newer utterance
    while (done < samples.size()) {
      {
        std::lock_guard lock(mutex_);
        if (stopping_ || has_pending_) {
          snd_pcm_drop(pcm_);
          return {};
        }
      }
      const size_t n = std::min(chunk, samples.size() - done);
      const snd_pcm_sframes_t written = snd_pcm_writei(pcm_, samples.data() + done, n);
      if (written < 0) {
        // An underrun (EPIPE) or a suspend (ESTRPIPE): recover and go on.
        err = snd_pcm_recover(pcm_, static_cast<int>(written), 1);
        if (err < 0) return make_error(fmt::format("audio {}: {}", device_, snd_strerror(err)));
        continue;
      }
      done += static_cast<size_t>(written);
    }
    snd_pcm_drain(pcm_);
    return {};
  }

  std::string device_;
  snd_pcm_t* pcm_;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::vector<int16_t> pending_;
  int pending_rate_ = 0;
  bool has_pending_ = false, stopping_ = false;
  std::string last_error_;
  std::thread thread_;
};

}  // namespace

Result<std::unique_ptr<AlsaOutput>> AlsaOutput::open(const std::string& device) {
  snd_pcm_t* pcm = nullptr;
  const int err = snd_pcm_open(&pcm, device.c_str(), SND_PCM_STREAM_PLAYBACK, 0);
  if (err < 0) return make_error(fmt::format("audio {}: cannot open: {} (aplay -L lists the PCMs)", device, snd_strerror(err)));
  return std::unique_ptr<AlsaOutput>(std::make_unique<AlsaPcmOutput>(device, pcm));
}

}  // namespace touchshell::hw
