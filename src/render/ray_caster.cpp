#include "binpick/render/ray_caster.hpp"

#include <limits>
#include <vector>

#include <embree3/rtcore.h>

#include "binpick/error.hpp"

namespace binpick::render {
namespace {

// One Embree device for the process; Embree devices are thread-safe.
RTCDevice shared_device() {
  static const std::shared_ptr<RTCDeviceTy> device = [] {
    RTCDevice d = rtcNewDevice("threads=1");
    if (d == nullptr) throw Error("Embree: cannot create a device");
    return std::shared_ptr<RTCDeviceTy>(d, rtcReleaseDevice);
  }();
  return device.get();
}

RTCRay make_ray(const Vec3& origin, const Vec3& direction, double max_distance) {
  RTCRay ray{};
  ray.org_x = static_cast<float>(origin.x());
  ray.org_y = static_cast<float>(origin.y());
  ray.org_z = static_cast<float>(origin.z());
  ray.dir_x = static_cast<float>(direction.x());
  ray.dir_y = static_cast<float>(direction.y());
  ray.dir_z = static_cast<float>(direction.z());
  ray.tnear = 0.0f;
  ray.tfar = static_cast<float>(max_distance);
  ray.mask = std::numeric_limits<unsigned>::max();
  return ray;
}

}  // namespace

struct RayCaster::Impl {
  RTCScene scene = rtcNewScene(shared_device());
  std::vector<int> ids;  // by Embree geometry id
  bool committed = false;
  // Robust (watertight) traversal: a ray through a shared edge never slips between triangles.
  Impl() { rtcSetSceneFlags(scene, RTC_SCENE_FLAG_ROBUST); }
  ~Impl() { rtcReleaseScene(scene); }
};

RayCaster::RayCaster() : impl_(std::make_unique<Impl>()) {}
RayCaster::~RayCaster() = default;
RayCaster::RayCaster(RayCaster&&) noexcept = default;
RayCaster& RayCaster::operator=(RayCaster&&) noexcept = default;

void RayCaster::add(const geometry::TriangleMesh& mesh, const Pose& T_world_mesh, int id) {
  if (mesh.empty()) return;
  RTCGeometry geom = rtcNewGeometry(shared_device(), RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                               3 * sizeof(float), mesh.vertices.size()));
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    const Vec3 p = T_world_mesh * mesh.vertices[i];
    for (int k = 0; k < 3; ++k) vertices[3 * i + k] = static_cast<float>(p[k]);
  }
  auto* indices = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                                 3 * sizeof(unsigned), mesh.triangles.size()));
  for (std::size_t i = 0; i < mesh.triangles.size(); ++i)
    for (int k = 0; k < 3; ++k) indices[3 * i + k] = static_cast<unsigned>(mesh.triangles[i][k]);
  rtcCommitGeometry(geom);
  const unsigned geom_id = rtcAttachGeometry(impl_->scene, geom);
  rtcReleaseGeometry(geom);
  if (impl_->ids.size() <= geom_id) impl_->ids.resize(geom_id + 1);
  impl_->ids[geom_id] = id;
  impl_->committed = false;
}

void RayCaster::commit() {
  rtcCommitScene(impl_->scene);
  impl_->committed = true;
}

std::optional<RayCaster::Hit> RayCaster::intersect(const Vec3& origin, const Vec3& direction,
                                                   double max_distance) const {
  if (!impl_->committed) throw Error("RayCaster: commit() before intersect()");
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRayHit rayhit{};
  rayhit.ray = make_ray(origin, direction, max_distance);
  rayhit.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rayhit.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(impl_->scene, &context, &rayhit);
  if (rayhit.hit.geomID == RTC_INVALID_GEOMETRY_ID) return std::nullopt;
  const Vec3 normal = Vec3(rayhit.hit.Ng_x, rayhit.hit.Ng_y, rayhit.hit.Ng_z).normalized();
  return Hit{rayhit.ray.tfar, impl_->ids[rayhit.hit.geomID], normal};
}

bool RayCaster::occluded(const Vec3& origin, const Vec3& direction, double max_distance) const {
  if (!impl_->committed) throw Error("RayCaster: commit() before occluded()");
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRay ray = make_ray(origin, direction, max_distance);
  rtcOccluded1(impl_->scene, &context, &ray);
  return ray.tfar < 0.0f;  // Embree sets tfar = -inf when occluded
}

namespace {
constexpr int kPacket = 16;

template <typename Packet>
void load_packet(Packet& packet, const std::vector<RayCaster::Ray>& rays, std::size_t first, int* valid) {
  for (int k = 0; k < kPacket; ++k) {
    const std::size_t i = first + static_cast<std::size_t>(k);
    valid[k] = i < rays.size() ? -1 : 0;
    const RayCaster::Ray& r = rays[std::min(i, rays.size() - 1)];
    packet.org_x[k] = static_cast<float>(r.origin.x());
    packet.org_y[k] = static_cast<float>(r.origin.y());
    packet.org_z[k] = static_cast<float>(r.origin.z());
    packet.dir_x[k] = static_cast<float>(r.direction.x());
    packet.dir_y[k] = static_cast<float>(r.direction.y());
    packet.dir_z[k] = static_cast<float>(r.direction.z());
    packet.tnear[k] = 0.0f;
    packet.tfar[k] = static_cast<float>(r.max_distance);
    packet.mask[k] = std::numeric_limits<unsigned>::max();
    packet.time[k] = 0.0f;
    packet.flags[k] = 0;
  }
}
}  // namespace

std::vector<std::optional<RayCaster::Hit>> RayCaster::intersect(const std::vector<Ray>& rays) const {
  if (!impl_->committed) throw Error("RayCaster: commit() before intersect()");
  std::vector<std::optional<Hit>> hits(rays.size());
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  for (std::size_t first = 0; first < rays.size(); first += kPacket) {
    alignas(64) RTCRayHit16 packet;
    alignas(64) int valid[kPacket];
    load_packet(packet.ray, rays, first, valid);
    for (int k = 0; k < kPacket; ++k) {
      packet.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
      packet.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
    }
    rtcIntersect16(valid, impl_->scene, &context, &packet);
    for (int k = 0; k < kPacket && first + k < rays.size(); ++k) {
      if (packet.hit.geomID[k] == RTC_INVALID_GEOMETRY_ID) continue;
      const Vec3 normal = Vec3(packet.hit.Ng_x[k], packet.hit.Ng_y[k], packet.hit.Ng_z[k]).normalized();
      hits[first + k] = Hit{packet.ray.tfar[k], impl_->ids[packet.hit.geomID[k]], normal};
    }
  }
  return hits;
}

std::vector<bool> RayCaster::occluded(const std::vector<Ray>& rays) const {
  if (!impl_->committed) throw Error("RayCaster: commit() before occluded()");
  std::vector<bool> result(rays.size(), false);
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  for (std::size_t first = 0; first < rays.size(); first += kPacket) {
    alignas(64) RTCRay16 packet;
    alignas(64) int valid[kPacket];
    load_packet(packet, rays, first, valid);
    rtcOccluded16(valid, impl_->scene, &context, &packet);
    for (int k = 0; k < kPacket && first + k < rays.size(); ++k) result[first + k] = packet.tfar[k] < 0.0f;
  }
  return result;
}

}  // namespace binpick::render
