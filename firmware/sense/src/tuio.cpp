#include "touchshell/sense/tuio.h"

#include <fmt/format.h>
#include <lo/lo.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>

namespace touchshell::sense {
namespace {

constexpr int64_t kNtpUnixOffsetSeconds = 2'208'988'800;  // 1900-01-01 to 1970-01-01

OscMessage message(std::string path, std::vector<OscArgument> arguments) { return {std::move(path), std::move(arguments)}; }

std::vector<OscArgument> session_ids(const std::vector<TouchEvent>& active) {
  std::vector<OscArgument> ids;
  for (const TouchEvent& e : active) ids.emplace_back(static_cast<int32_t>(e.id));
  return ids;
}

}  // namespace

TuioSpace TuioSpace::for_table(const LookupTable& lut) {
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::max()), hi = -lo;
  const ImageSize p = lut.projector_size();
  for (int y = 0; y < p.height; y += 8) {
    for (int x = 0; x < p.width; x += 8) {
      if (const auto s = lut.projector(x, y)) lo = lo.cwiseMin(s->gfx3), hi = hi.cwiseMax(s->gfx3);
    }
  }
  TuioSpace space;
  if (!(hi.x() >= lo.x())) return space;  // an empty table: the identity cube of 1 mm
  space.size_mm = std::max(1.0f, 1.1f * (hi - lo).maxCoeff());
  space.origin = 0.5f * (lo + hi) - Eigen::Vector3f::Constant(0.5f * space.size_mm);
  return space;
}

OscTimeTag osc_time(Nanoseconds steady_ns, int64_t wall_minus_steady_ns) {
  const int64_t unix_ns = steady_ns + wall_minus_steady_ns;
  const int64_t seconds = unix_ns / 1'000'000'000;
  const int64_t rest = unix_ns % 1'000'000'000;
  OscTimeTag t;
  t.seconds = static_cast<uint32_t>(seconds + kNtpUnixOffsetSeconds);
  t.fraction = static_cast<uint32_t>((static_cast<uint64_t>(rest) << 32) / 1'000'000'000ULL);
  return t;
}

std::vector<OscBundle> tuio_bundles(const TuioFrame& frame, const TuioProfile& p) {
  const float w = static_cast<float>(std::max(1, p.projector.width)), h = static_cast<float>(std::max(1, p.projector.height));
  std::vector<OscBundle> bundles;
  if (p.version == "2.0") {
    OscBundle b;
    const int32_t dim = static_cast<int32_t>((static_cast<uint32_t>(p.projector.width) << 16) | static_cast<uint32_t>(p.projector.height));
    b.push_back(message("/tuio2/frm", {static_cast<int32_t>(frame.frame_id), frame.time, dim, p.source}));
    for (const TouchEvent& e : frame.active) {
      const Eigen::Vector3f g = p.space.normalise(e.gfx3);
      const float radius = static_cast<float>(std::sqrt(std::max(0.0, e.area_mm2) / std::numbers::pi)) / p.space.size_mm;
      const float press = static_cast<float>(std::clamp(e.confidence / 2.0, 0.0, 1.0));
      // tu_id 0: a finger of unknown hand and user; c_id 0: no component.
      b.push_back(message("/tuio2/ptr", {static_cast<int32_t>(e.id), int32_t{0}, int32_t{0}, static_cast<float>(e.pro2.x()) / w,
                                         static_cast<float>(e.pro2.y()) / h, 0.0f, 0.0f, radius, press,
                                         static_cast<float>(e.pro2_velocity.x()) / w, static_cast<float>(e.pro2_velocity.y()) / h, 0.0f,
                                         0.0f, 0.0f}));
      // The 3D pointer's axis is the surface normal at the touch.
      b.push_back(message("/tuio2/p3d", {static_cast<int32_t>(e.id), int32_t{0}, int32_t{0}, g.x(), g.y(), g.z(), e.normal.x(), e.normal.y(),
                                         e.normal.z(), radius}));
    }
    b.push_back(message("/tuio2/alv", session_ids(frame.active)));
    bundles.push_back(std::move(b));
    return bundles;
  }
  for (const bool three_d : {false, true}) {
    const std::string path = three_d ? "/tuio/3Dcur" : "/tuio/2Dcur";
    OscBundle b;
    b.push_back(message(path, {std::string("source"), p.source}));
    std::vector<OscArgument> alive{std::string("alive")};
    for (auto& id : session_ids(frame.active)) alive.push_back(id);
    b.push_back(message(path, std::move(alive)));
    for (const TouchEvent& e : frame.active) {
      if (three_d) {
        const Eigen::Vector3f g = p.space.normalise(e.gfx3);
        const Eigen::Vector3f v = e.gfx3_velocity / p.space.size_mm;
        b.push_back(message(path, {std::string("set"), static_cast<int32_t>(e.id), g.x(), g.y(), g.z(), v.x(), v.y(), v.z(), 0.0f}));
      } else {
        b.push_back(message(path, {std::string("set"), static_cast<int32_t>(e.id), static_cast<float>(e.pro2.x()) / w,
                                   static_cast<float>(e.pro2.y()) / h, static_cast<float>(e.pro2_velocity.x()) / w,
                                   static_cast<float>(e.pro2_velocity.y()) / h, 0.0f}));
      }
    }
    b.push_back(message(path, {std::string("fseq"), static_cast<int32_t>(frame.frame_id)}));
    bundles.push_back(std::move(b));
  }
  return bundles;
}

TuioSender::TuioSender(void* address, std::string where, TuioProfile profile)
    : address_(address), where_(std::move(where)), profile_(std::move(profile)) {
  const auto wall = std::chrono::system_clock::now().time_since_epoch();
  const auto steady = std::chrono::steady_clock::now().time_since_epoch();
  wall_minus_steady_ns_ = std::chrono::duration_cast<std::chrono::nanoseconds>(wall - steady).count();
}

TuioSender::~TuioSender() { lo_address_free(static_cast<lo_address>(address_)); }

Result<std::unique_ptr<TuioSender>> TuioSender::open(const std::string& host, int port, TuioProfile profile) {
  const std::string where = fmt::format("tuio: {}:{}", host, port);
  if (port < 1 || port > 65535) return make_error(fmt::format("{}: the port must be 1 to 65535", where));
  if (profile.version != "1.1" && profile.version != "2.0") {
    return make_error(fmt::format("{}: TUIO version \"{}\" is not one this sends (1.1 or 2.0)", where, profile.version));
  }
  lo_address a = lo_address_new(host.c_str(), std::to_string(port).c_str());
  if (a == nullptr) return make_error(fmt::format("{}: cannot make an address of it", where));
  return std::unique_ptr<TuioSender>(new TuioSender(a, where, std::move(profile)));
}

Status TuioSender::send(const std::vector<TouchEvent>& active, Nanoseconds timestamp) {
  TuioFrame frame;
  frame.frame_id = ++frame_id_;
  frame.time = osc_time(timestamp, wall_minus_steady_ns_);
  frame.active = active;
  for (const OscBundle& bundle : tuio_bundles(frame, profile_)) {
    lo_timetag tag{frame.time.seconds, frame.time.fraction};
    lo_bundle b = lo_bundle_new(tag);
    for (const OscMessage& m : bundle) {
      lo_message msg = lo_message_new();
      for (const OscArgument& arg : m.arguments) {
        if (const auto* i = std::get_if<int32_t>(&arg)) lo_message_add_int32(msg, *i);
        else if (const auto* f = std::get_if<float>(&arg)) lo_message_add_float(msg, *f);
        else if (const auto* s = std::get_if<std::string>(&arg)) lo_message_add_string(msg, s->c_str());
        else if (const auto* t = std::get_if<OscTimeTag>(&arg)) lo_message_add_timetag(msg, lo_timetag{t->seconds, t->fraction});
      }
      lo_bundle_add_message(b, m.path.c_str(), msg);
    }
    const int sent = lo_send_bundle(static_cast<lo_address>(address_), b);
    lo_bundle_free_recursive(b);
    if (sent < 0) {
      return make_error(fmt::format("{}: sending failed: {}", where_, lo_address_errstr(static_cast<lo_address>(address_))));
    }
  }
  return {};
}

}  // namespace touchshell::sense
