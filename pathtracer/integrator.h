#pragma once
// The camera-side path tracer: free-flight sampling, phase / cosine sampling,
// Russian roulette, and at every vertex the last scattering vertex before each
// beam drawn by several strategies combined with the balance heuristic:
//   dist  next-event estimation at the free-flight vertex,
//   eq    equiangular point on the segment,
//   bp    beam-profile point on the segment,
//   line  point sampled on the beam, connected to the vertex (beam_line.h).
// Surface vertices use next-event estimation to each beam (shadow rays only
// when there is geometry). Pencil beams (B_l = 0) are reached by line and by
// their surface spot. The camera's own connection to the beams is light
// tracing (splat.h), MIS-weighted against the camera rays' strategies.
//
// Radiance is per the beam powers as given (W / (m^2 sr)).
#include <vector>

#include "pathtracer/beam_line.h"
#include "pathtracer/tracing_context.h"

namespace bs::pt {

// The output channels of one estimate. "medium" / "surface": the first
// scattering event seen from the eye (the last before the eye along the
// light's way) happened in the medium / on a surface. "single": exactly one
// scattering event (medium or surface) on the path; "multiple": more.
struct Channels {
  double total = 0, medium = 0, surface = 0, single = 0, multiple = 0;
  void add(double v, bool first_medium, int events) {
    total += v;
    (first_medium ? medium : surface) += v;
    (events == 1 ? single : multiple) += v;
  }
  static constexpr int kCount = 5;
  double operator[](int i) const { return i == 0 ? total : i == 1 ? medium : i == 2 ? surface : i == 3 ? single : multiple; }
};
inline const char* channel_name(int i) {
  static const char* n[] = {"total", "medium", "surface", "single", "multiple"};
  return n[i];
}

class Integrator {
 public:
  // splats_per_pass: light-traced samples per pass and beam (splat.h), for the
  // camera rays' balance heuristic.
  Integrator(const TracingContext& ctx, const std::vector<BeamLine>& lines, const Camera& cam, uint64_t splats_per_pass);
  // One camera path for the primary ray (origin at the camera).
  Channels trace(const Ray& primary, Sampler& s) const;

  struct Origin;  // the vertex a segment leaves from (integrator.cpp)

 private:
  struct SegmentSamplers;  // per-beam eq / bp samplers of one segment
  void vertex_strategies(const Origin& o, Sampler& s, Channels& out, bool first_medium) const;
  // Balance-heuristic contribution of medium point y lit by beam l (B_l > 0),
  // reached from o. Exactly one of `line` (y drawn on the beam) and `seg` (y
  // drawn on o's outgoing segment, whose samplers these are) is non-null.
  double connect_medium(const Origin& o, const BeamLine& l, const Vec3& y, const struct LinePoint* line,
                        const SegmentSamplers* seg) const;
  double connect_pencil(const Origin& o, const BeamLine& l, const LinePoint& p) const;
  double connect_spot(const Origin& o, const PencilSpot& spot) const;
  double surface_nee(const Origin& x, const BeamLight& b) const;

  const TracingContext& ctx_;
  const std::vector<BeamLine>& lines_;
  const Camera& cam_;
  double n_splat_;
};

}  // namespace bs::pt
