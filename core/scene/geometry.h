#pragma once
// Opaque diffuse surfaces traced with Embree 3. The scene builds one only when
// it has geometry: with no shapes there is no device and no BVH, and every
// query answers "no hit" at no cost.
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/util/math.h"

namespace bs {

struct ShapeSpec {
  enum class Kind { Plane, Box, Mesh };
  Kind kind = Kind::Plane;
  double albedo = 0.5;          // diffuse (Lambertian) reflectance in [0, 1]; 0 = black
  Vec3 point, normal{0, 0, 1};  // plane: a point on it and its normal
  double half_size = 1e4;       // plane: half edge of the square it is built as, length
  Vec3 min, max;                // box corners
  std::string file;             // mesh: OBJ path (resolved against the scene file's folder)
  Vec3 translate;               // mesh: applied after scale
  double scale = 1.0;
};

struct SurfaceHit {
  double t = kInf;  // ray distance, length
  Vec3 n;           // unit geometric normal, facing the incoming ray
  double albedo = 0;
  unsigned shape = 0;  // index into the scene's shapes
};

class Geometry {
 public:
  Geometry();  // empty: no device, no BVH
  explicit Geometry(const std::vector<ShapeSpec>& shapes);  // throws InputError on a bad mesh
  ~Geometry();
  Geometry(Geometry&&) noexcept;
  Geometry& operator=(Geometry&&) noexcept;
  bool empty() const { return impl_ == nullptr; }
  size_t triangle_count() const;
  std::optional<SurfaceHit> intersect(const Ray& r, double tmin, double tmax) const;
  bool occluded(const Ray& r, double tmin, double tmax) const;

  struct Impl;  // Embree handles (public only for geometry.cpp's helpers)

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace bs
