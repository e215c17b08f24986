#include "core/scene/geometry.h"

#include <embree3/rtcore.h>
#include <fmt/format.h>

#include <array>

#include "core/util/error.h"
#include "core/scene/obj_reader.h"

namespace bs {

struct Geometry::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  std::vector<double> albedo;  // per Embree geometry id
  size_t triangles = 0;
  ~Impl() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
  }
};

namespace {

// Embree calls this from C; it must not throw. Failures also surface as
// a null handle or a failed commit, which the callers check.
void embree_error(void*, RTCError code, const char* str) {
  fmt::print(stderr, "Embree error {}: {}\n", static_cast<int>(code), str ? str : "");
}

using Tri = std::array<unsigned, 3>;

void add_mesh(Geometry::Impl& g, const std::vector<Vec3>& v, const std::vector<Tri>& t, double albedo) {
  RTCGeometry geom = rtcNewGeometry(g.device, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* vb = static_cast<float*>(
      rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), v.size()));
  for (size_t i = 0; i < v.size(); ++i) {
    vb[3 * i] = static_cast<float>(v[i].x);
    vb[3 * i + 1] = static_cast<float>(v[i].y);
    vb[3 * i + 2] = static_cast<float>(v[i].z);
  }
  auto* ib = static_cast<unsigned*>(
      rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), t.size()));
  for (size_t i = 0; i < t.size(); ++i)
    for (int k = 0; k < 3; ++k) ib[3 * i + k] = t[i][k];
  rtcCommitGeometry(geom);
  const unsigned id = rtcAttachGeometry(g.scene, geom);
  rtcReleaseGeometry(geom);
  if (g.albedo.size() <= id) g.albedo.resize(id + 1);
  g.albedo[id] = albedo;
  g.triangles += t.size();
}

void add_plane(Geometry::Impl& g, const ShapeSpec& s) {
  const Frame f(normalize(s.normal));
  const double h = s.half_size;
  std::vector<Vec3> v = {s.point + (f.u * -h + f.v * -h), s.point + (f.u * h + f.v * -h),
                         s.point + (f.u * h + f.v * h), s.point + (f.u * -h + f.v * h)};
  add_mesh(g, v, {{0, 1, 2}, {0, 2, 3}}, s.albedo);
}

void add_box(Geometry::Impl& g, const ShapeSpec& s) {
  std::vector<Vec3> v;
  for (int i = 0; i < 8; ++i)
    v.push_back({(i & 1) ? s.max.x : s.min.x, (i & 2) ? s.max.y : s.min.y, (i & 4) ? s.max.z : s.min.z});
  const std::vector<Tri> t = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                              {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  add_mesh(g, v, t, s.albedo);
}

void add_obj(Geometry::Impl& g, const ShapeSpec& s) {
  const TriangleMesh m = read_obj(s.file, s.scale, s.translate);
  add_mesh(g, m.vertices, m.faces, s.albedo);
}

RTCRay to_rtc(const Ray& r, double tmin, double tmax) {
  RTCRay ray;
  ray.org_x = static_cast<float>(r.o.x);
  ray.org_y = static_cast<float>(r.o.y);
  ray.org_z = static_cast<float>(r.o.z);
  ray.dir_x = static_cast<float>(r.d.x);
  ray.dir_y = static_cast<float>(r.d.y);
  ray.dir_z = static_cast<float>(r.d.z);
  ray.tnear = static_cast<float>(tmin);
  ray.tfar = std::isfinite(tmax) ? static_cast<float>(tmax) : std::numeric_limits<float>::infinity();
  ray.time = 0;
  ray.mask = 0xFFFFFFFFu;
  ray.id = 0;
  ray.flags = 0;
  return ray;
}

}  // namespace

Geometry::Geometry() = default;
Geometry::~Geometry() = default;
Geometry::Geometry(Geometry&&) noexcept = default;
Geometry& Geometry::operator=(Geometry&&) noexcept = default;

Geometry::Geometry(const std::vector<ShapeSpec>& shapes) {
  if (shapes.empty()) return;
  impl_ = std::make_unique<Impl>();
  impl_->device = rtcNewDevice("verbose=0");
  if (!impl_->device) throw std::runtime_error("Embree: cannot create device");
  rtcSetDeviceErrorFunction(impl_->device, embree_error, nullptr);
  impl_->scene = rtcNewScene(impl_->device);
  rtcSetSceneFlags(impl_->scene, RTC_SCENE_FLAG_ROBUST);
  for (const ShapeSpec& s : shapes) {
    switch (s.kind) {
      case ShapeSpec::Kind::Plane: add_plane(*impl_, s); break;
      case ShapeSpec::Kind::Box: add_box(*impl_, s); break;
      case ShapeSpec::Kind::Mesh: add_obj(*impl_, s); break;
    }
  }
  rtcCommitScene(impl_->scene);
}

size_t Geometry::triangle_count() const { return impl_ ? impl_->triangles : 0; }

std::optional<SurfaceHit> Geometry::intersect(const Ray& r, double tmin, double tmax) const {
  if (!impl_) return std::nullopt;
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRayHit rh;
  rh.ray = to_rtc(r, tmin, tmax);
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(impl_->scene, &ctx, &rh);
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return std::nullopt;
  SurfaceHit h;
  h.t = rh.ray.tfar;
  Vec3 n = normalize(Vec3{rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z});
  if (dot(n, r.d) > 0) n = -n;
  h.n = n;
  h.shape = rh.hit.geomID;
  h.albedo = impl_->albedo[rh.hit.geomID];
  return h;
}

bool Geometry::occluded(const Ray& r, double tmin, double tmax) const {
  if (!impl_) return false;
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRay ray = to_rtc(r, tmin, tmax);
  rtcOccluded1(impl_->scene, &ctx, &ray);
  return ray.tfar < 0;
}

}  // namespace bs
