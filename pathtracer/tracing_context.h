#pragma once
// What every part of the path tracer reads: the scene's medium, phase
// function, beams and (optional) Embree geometry, with the small geometric
// queries they share. With no geometry nothing here casts a ray; with a
// homogeneous unbounded medium transmittance is one exp().
#include <memory>
#include <utility>
#include <vector>

#include "core/scene/geometry.h"
#include "core/scene/scene.h"
#include "pathtracer/options.h"

namespace bs::pt {

// Offset for rays leaving a surface, relative to the coordinates' magnitude
// (Embree works in float).
inline double surface_eps(const Vec3& x) {
  return 1e-5 * std::max({1.0, std::abs(x.x), std::abs(x.y), std::abs(x.z)});
}

struct TracingContext {
  const Scene& scene;
  const Geometry& geometry;
  const PathTracerOptions& options;
  bool medium_present = false;      // sigma_s > 0 and some density somewhere: light can scatter
  bool extinction_present = false;  // sigma_t > 0 and some density: free flights can end
  std::unique_ptr<const PhaseFunction> fast_phase;  // null: the scene's own

  TracingContext(const Scene& s, const Geometry& g, const PathTracerOptions& o);
  const Medium& medium() const { return scene.medium; }
  // The scene's phase function, or the same evaluated without acos
  // (gaussian_phase_fast.h) where the scene's is Gaussian.
  const PhaseFunction& phase() const { return fast_phase ? *fast_phase : *scene.phase; }
  // Interval of ray parameters [t0, t1] within [0, tmax] where the medium can
  // be non-zero (the slab, if any); t1 <= t0 when there is none.
  std::pair<double, double> medium_interval(const Ray& r, double tmax) const;
  // Distance to the first surface along r beyond tmin (+inf: none).
  double hit_distance(const Ray& r, double tmin) const;
  // Transmittance between two points (closed form).
  double transmittance(const Vec3& a, const Vec3& b) const;
};

}  // namespace bs::pt
