#pragma once
// Touches out as TUIO over OSC/UDP (liblo), for any TUIO client (docs/sensing.md):
//   TUIO 1.1: /tuio/2Dcur (PRO2 over the projector's size, 0..1) and /tuio/3Dcur (GFX3 in
//             a cube around the shell, 0..1), each frame one bundle per profile with
//             source, alive, set (one per live touch) and fseq;
//   TUIO 2.0: /tuio2/frm, then /tuio2/ptr and /tuio2/p3d per live touch, then /tuio2/alv.
// Building the messages is pure (tuio_bundles); TuioSender only puts them on the wire.

#include <cstdint>
#include <memory>
#include <string>
#include <variant>
#include <vector>

#include "touchshell/core/lookup_table.h"
#include "touchshell/sense/tracking.h"

namespace touchshell::sense {

// GFX3 -> 0..1 on each axis: a cube of side `size_mm` from `origin`, the same scale on every
// axis so that distances and angles keep their shape. for_table centres the cube on the
// shell's bounding box with a 10 % margin.
struct TuioSpace {
  Eigen::Vector3f origin = Eigen::Vector3f::Zero();
  float size_mm = 1;
  static TuioSpace for_table(const LookupTable& lut);
  Eigen::Vector3f normalise(const Eigen::Vector3f& gfx3) const { return (gfx3 - origin) / size_mm; }
};

struct OscTimeTag {
  uint32_t seconds = 0, fraction = 0;  // NTP: since 1900
};
using OscArgument = std::variant<int32_t, float, std::string, OscTimeTag>;
struct OscMessage {
  std::string path;
  std::vector<OscArgument> arguments;
};
using OscBundle = std::vector<OscMessage>;

struct TuioFrame {
  uint32_t frame_id = 0;          // fseq: counts frames sent
  OscTimeTag time;                // of the frame set
  std::vector<TouchEvent> active; // the live touches
};

struct TuioProfile {
  std::string version = "1.1";   // "1.1" or "2.0"
  std::string source = "touchshell";  // the source name clients see
  ImageSize projector{1920, 1080};
  TuioSpace space;
};

// One frame's bundles: two for TUIO 1.1 (2Dcur, 3Dcur), one for TUIO 2.0.
std::vector<OscBundle> tuio_bundles(const TuioFrame& frame, const TuioProfile& profile);

// Steady-clock nanoseconds to an OSC time tag, taking `wall_minus_steady_ns` to reach
// wall-clock time (pure).
OscTimeTag osc_time(Nanoseconds steady_ns, int64_t wall_minus_steady_ns);

class TuioSender {
 public:
  // host and port of the receiver; errors name them.
  static Result<std::unique_ptr<TuioSender>> open(const std::string& host, int port, TuioProfile profile);
  ~TuioSender();
  TuioSender(const TuioSender&) = delete;
  TuioSender& operator=(const TuioSender&) = delete;

  // Sends this frame set's live touches; fseq counts up. Not thread-safe: one thread sends.
  Status send(const std::vector<TouchEvent>& active, Nanoseconds timestamp);
  const TuioProfile& profile() const { return profile_; }
  uint64_t frames_sent() const { return frame_id_; }

 private:
  TuioSender(void* address, std::string where, TuioProfile profile);
  void* address_;  // liblo's lo_address (a void*), kept out of this header
  std::string where_;
  TuioProfile profile_;
  uint32_t frame_id_ = 0;
  int64_t wall_minus_steady_ns_ = 0;
};

}  // namespace touchshell::sense
