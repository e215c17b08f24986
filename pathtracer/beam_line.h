#pragma once
// Light-side sampling of the last scattering vertex: a point y on the beam
// itself, connected to a path vertex x. The beam direction w is drawn from the
// beam's angular profile (exactly: I(w) / pdf(w) = power), then the distance s
// along the beam ray by equiangular sampling about x, so the 1/|x - y|^2 of
// the connection cancels. For a pencil beam (B_l = 0) w is the axis and this
// is the only way to light a vertex from the beam (besides the spot where the
// beam meets a surface, see PencilSpot).
//
// pdf() is over volume (1/length^3) for a beam of B_l > 0: p_w(w) p_s(s) / s^2;
// for a pencil beam it is over length along the axis (1/length).
#include <optional>

#include "pathtracer/distance_samplers.h"
#include "pathtracer/tracing_context.h"

namespace bs::pt {

// Where a pencil beam first meets a surface (the light's virtual point light).
struct PencilSpot {
  Vec3 x, n;                // position; unit normal facing the light
  double albedo = 0;
  double flux = 0;          // beam power times transmittance to the spot, W
};

struct LinePoint {
  Vec3 y;          // the sampled point
  Vec3 w;          // beam direction light -> y, unit
  double s = 0;    // distance light -> y
  double pdf = 0;  // see the header comment; 0: no sample
};

class BeamLine {
 public:
  BeamLine(const TracingContext& ctx, const BeamLight& beam);
  const BeamLight& beam() const { return *beam_; }
  LinePoint sample(const Vec3& x, Sampler& s) const;
  // Density of sample(x, .) at y (a beam of B_l > 0 only).
  double pdf(const Vec3& x, const Vec3& y) const;
  // Density of sample(x, .) at axis point y of a pencil beam (1/length).
  double pdf_axis(const Vec3& x, const Vec3& y) const;
  // Scattering-medium extent [s0, s1] of the beam ray in direction w.
  std::pair<double, double> extent(const Vec3& w) const;
  const std::optional<PencilSpot>& spot() const { return spot_; }
  // Which narrow-beam strategies serve this beam (options.h, narrow_B_l);
  // a pencil beam always uses the line (nothing else can reach it).
  bool use_bp() const { return use_bp_; }
  bool use_line() const { return use_line_; }

 private:
  const TracingContext* ctx_;
  const BeamLight* beam_;
  std::pair<double, double> pencil_extent_{0, 0};
  std::optional<PencilSpot> spot_;
  bool use_bp_ = false, use_line_ = false;
};

}  // namespace bs::pt
