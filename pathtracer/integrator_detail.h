#pragma once
// What integrator.cpp and camera_walk.cpp share beyond integrator.h.
#include <array>
#include <optional>

#include "pathtracer/integrator.h"
#include "pathtracer/join_pool.h"

namespace bs::pt {

struct Integrator::SegmentSamplers {
  std::optional<Equiangular> eq;
  std::optional<BeamProfile> bp;
  double pdf(double t) const {
    return (eq && eq->valid() ? eq->pdf(t) : 0.0) + (bp && bp->valid() ? bp->pdf(t) : 0.0);
  }
};

// The state of one camera walk between trace()'s steps.
struct Integrator::Walk {
  PathVertex o;                // the current vertex
  Ray ray;                     // the segment leaving it
  double fdir = 1, pdir = 1;   // directional factor and density of the segment's direction
  bool first_medium = true;    // Channels::add's first_medium for what is found from o on
  Channels out;
  const JoinPool* pool = nullptr;
  uint64_t pixel = 0;
  int per_beam = 1;            // subpaths per beam each vertex joins (or resamples from)
  std::array<SegmentSamplers, kMaxBeams> seg;  // the scene parser allows no more
};

}  // namespace bs::pt
