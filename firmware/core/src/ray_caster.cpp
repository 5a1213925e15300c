#include "touchshell/core/ray_caster.h"

#include <embree3/rtcore.h>
#include <fmt/format.h>

#include <algorithm>
#include <cassert>
#include <string>
#include <thread>
#include <vector>

#include "touchshell/core/log.h"

namespace touchshell {
namespace {

spdlog::logger& logger() {
  static spdlog::logger& l = log::category("raycast");
  return l;
}

// Embree reports errors through a callback; the last one is kept so that create() can
// name it in its error.
void on_embree_error(void* user, RTCError code, const char* message) {
  auto* last = static_cast<std::string*>(user);
  *last = fmt::format("embree error {}: {}", static_cast<int>(code), message ? message : "");
  logger().error("{}", *last);
}

constexpr int kPacket = 16;

// The point of triangle abc nearest p, by the Voronoi regions of its vertices, edges and face
// (Ericson, Real-Time Collision Detection, 5.1.5). Embree's point query finds the candidate
// triangles; the distance to each is ours to compute.
Eigen::Vector3f closest_on_triangle(const Eigen::Vector3f& p, const Eigen::Vector3f& a, const Eigen::Vector3f& b,
                                    const Eigen::Vector3f& c) {
  const Eigen::Vector3f ab = b - a, ac = c - a, ap = p - a;
  const float d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Eigen::Vector3f bp = p - b;
  const float d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const float vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + d1 / (d1 - d3) * ab;
  const Eigen::Vector3f cp = p - c;
  const float d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const float vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + d2 / (d2 - d6) * ac;
  const float va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) return b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b);
  const float denominator = 1.0f / (va + vb + vc);
  return a + ab * (vb * denominator) + ac * (vc * denominator);
}

}  // namespace

struct RayCaster::Impl {
  std::string last_error;
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  std::vector<Eigen::Vector3f> positions, normals;
  std::vector<Triangle> triangles;

  ~Impl() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
  }

  RayHit finish(float tfar, unsigned prim, float u, float v, unsigned geom) const {
    RayHit hit;
    if (geom == RTC_INVALID_GEOMETRY_ID) return hit;
    hit.hit = true;
    hit.distance = tfar;
    hit.triangle = prim;
    hit.barycentric = {u, v};
    const Triangle& t = triangles[prim];
    const Eigen::Vector3f n = (1.0f - u - v) * normals[t[0]] + u * normals[t[1]] + v * normals[t[2]];
    const float length = n.norm();
    hit.normal = length > 0 ? Eigen::Vector3f(n / length) : n;
    return hit;
  }

  void cast_range(const Ray* rays, RayHit* hits, size_t count, bool coherent) const {
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    context.flags = coherent ? RTC_INTERSECT_CONTEXT_FLAG_COHERENT
                             : RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT;
    size_t i = 0;
    for (; i + kPacket <= count; i += kPacket) {
      alignas(64) RTCRayHit16 packet;
      alignas(64) int valid[kPacket];
      for (int k = 0; k < kPacket; ++k) {
        const Ray& r = rays[i + k];
        valid[k] = -1;
        packet.ray.org_x[k] = r.origin.x();
        packet.ray.org_y[k] = r.origin.y();
        packet.ray.org_z[k] = r.origin.z();
        packet.ray.dir_x[k] = r.direction.x();
        packet.ray.dir_y[k] = r.direction.y();
        packet.ray.dir_z[k] = r.direction.z();
        packet.ray.tnear[k] = r.t_min;
        packet.ray.tfar[k] = r.t_max;
        packet.ray.time[k] = 0.0f;
        packet.ray.mask[k] = 0xFFFFFFFFu;
        packet.ray.id[k] = 0;
        packet.ray.flags[k] = 0;
        packet.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
        packet.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
      }
      rtcIntersect16(valid, scene, &context, &packet);
      for (int k = 0; k < kPacket; ++k) {
        hits[i + k] = finish(packet.ray.tfar[k], packet.hit.primID[k], packet.hit.u[k],
                             packet.hit.v[k], packet.hit.geomID[k]);
      }
    }
    for (; i < count; ++i) hits[i] = cast_one(rays[i], context);
  }

  RayHit cast_one(const Ray& r, RTCIntersectContext& context) const {
    RTCRayHit rh;
    rh.ray.org_x = r.origin.x();
    rh.ray.org_y = r.origin.y();
    rh.ray.org_z = r.origin.z();
    rh.ray.dir_x = r.direction.x();
    rh.ray.dir_y = r.direction.y();
    rh.ray.dir_z = r.direction.z();
    rh.ray.tnear = r.t_min;
    rh.ray.tfar = r.t_max;
    rh.ray.time = 0.0f;
    rh.ray.mask = 0xFFFFFFFFu;
    rh.ray.id = 0;
    rh.ray.flags = 0;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(scene, &context, &rh);
    return finish(rh.ray.tfar, rh.hit.primID, rh.hit.u, rh.hit.v, rh.hit.geomID);
  }
};

RayCaster::RayCaster(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
RayCaster::RayCaster(RayCaster&&) noexcept = default;
RayCaster& RayCaster::operator=(RayCaster&&) noexcept = default;
RayCaster::~RayCaster() = default;

Result<RayCaster> RayCaster::create(const TriangleMesh& mesh) {
  if (auto status = validate_mesh(mesh); !status) {
    return make_error("ray caster: invalid mesh: " + status.error().message);
  }
  if (mesh.normals.size() != mesh.positions.size()) {
    return make_error("ray caster: the mesh needs one normal per vertex");
  }
  if (mesh.triangles.empty()) return make_error("ray caster: the mesh has no triangles");

  auto impl = std::make_unique<Impl>();
  impl->device = rtcNewDevice(nullptr);
  if (impl->device == nullptr) {
    return make_error(fmt::format("ray caster: rtcNewDevice failed (error {})",
                                  static_cast<int>(rtcGetDeviceError(nullptr))));
  }
  rtcSetDeviceErrorFunction(impl->device, on_embree_error, &impl->last_error);

  impl->scene = rtcNewScene(impl->device);
  // ROBUST: watertight traversal, so that rays through shared edges never slip between two
  // triangles; the shell's surface must have no pinholes for the LUT.
  rtcSetSceneFlags(impl->scene, RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(impl->scene, RTC_BUILD_QUALITY_HIGH);

  RTCGeometry geometry = rtcNewGeometry(impl->device, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(
      geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float),
      mesh.positions.size()));
  auto* indices = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
      geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned),
      mesh.triangles.size()));
  if (vertices == nullptr || indices == nullptr) {
    rtcReleaseGeometry(geometry);
    return make_error("ray caster: rtcSetNewGeometryBuffer failed: " + impl->last_error);
  }
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    std::copy_n(mesh.positions[i].data(), 3, vertices + 3 * i);
  }
  for (size_t i = 0; i < mesh.triangles.size(); ++i) {
    std::copy_n(mesh.triangles[i].data(), 3, indices + 3 * i);
  }
  rtcCommitGeometry(geometry);
  rtcAttachGeometry(impl->scene, geometry);
  rtcReleaseGeometry(geometry);
  rtcCommitScene(impl->scene);
  if (rtcGetDeviceError(impl->device) != RTC_ERROR_NONE || !impl->last_error.empty()) {
    return make_error("ray caster: building the scene failed: " + impl->last_error);
  }
  impl->positions = mesh.positions;
  impl->normals = mesh.normals;
  impl->triangles = mesh.triangles;
  logger().debug("scene built: {} triangles", mesh.triangles.size());
  return RayCaster(std::move(impl));
}

RayHit RayCaster::cast(const Ray& ray) const {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  return impl_->cast_one(ray, context);
}

namespace {

struct PointQueryState {
  const std::vector<Eigen::Vector3f>* positions;
  const std::vector<Triangle>* triangles;
  ClosestPoint best;
};

bool on_point_query(RTCPointQueryFunctionArguments* args) {
  auto* state = static_cast<PointQueryState*>(args->userPtr);
  const Triangle& t = (*state->triangles)[args->primID];
  const Eigen::Vector3f p(args->query->x, args->query->y, args->query->z);
  const auto& v = *state->positions;
  const Eigen::Vector3f q = closest_on_triangle(p, v[t[0]], v[t[1]], v[t[2]]);
  const float d = (q - p).norm();
  if (d >= args->query->radius) return false;
  args->query->radius = d;  // only nearer triangles matter from now on
  state->best = {true, d, args->primID, q};
  return true;
}

}  // namespace

ClosestPoint RayCaster::closest_point(const Eigen::Vector3f& p, float max_distance) const {
  RTCPointQuery query;
  query.x = p.x();
  query.y = p.y();
  query.z = p.z();
  query.radius = max_distance;
  query.time = 0;
  RTCPointQueryContext context;
  rtcInitPointQueryContext(&context);
  PointQueryState state{&impl_->positions, &impl_->triangles, {}};
  rtcPointQuery(impl_->scene, &query, &context, on_point_query, &state);
  return state.best;
}

void RayCaster::cast(std::span<const Ray> rays, std::span<RayHit> hits,
                     const CastOptions& options) const {
  assert(rays.size() == hits.size());
  unsigned threads = options.threads == 0 ? std::max(1u, std::thread::hardware_concurrency())
                                          : options.threads;
  // Below a few packets per thread, starting threads costs more than it saves.
  threads = static_cast<unsigned>(std::min<size_t>(threads, rays.size() / (64 * kPacket) + 1));
  if (threads <= 1) {
    impl_->cast_range(rays.data(), hits.data(), rays.size(), options.coherent);
    return;
  }
  // Contiguous chunks, so that each thread keeps the coherence of neighbouring pixels.
  const size_t chunk = (rays.size() + threads - 1) / threads;
  std::vector<std::jthread> workers;
  workers.reserve(threads - 1);
  for (unsigned t = 1; t < threads; ++t) {
    const size_t begin = std::min(rays.size(), t * chunk);
    const size_t end = std::min(rays.size(), begin + chunk);
    workers.emplace_back([this, &rays, &hits, begin, end, &options] {
      impl_->cast_range(rays.data() + begin, hits.data() + begin, end - begin, options.coherent);
    });
  }
  impl_->cast_range(rays.data(), hits.data(), std::min(chunk, rays.size()), options.coherent);
}

size_t RayCaster::triangle_count() const { return impl_->triangles.size(); }

}  // namespace touchshell
