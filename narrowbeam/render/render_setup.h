#pragma once
// What the three renderers share: options parsed from the scene's
// NarrowBeamOptions (+ RunSettings), the camera rays, and per-beam extents.
//
// Beam extents (length units, along the beam from its source):
//  * reach: no light is followed farther than this from the source. It is
//    narrowbeam.axis_length when set; automatically the smallest of
//      - the depth at which sigma_a zeta = 25 (multiple scattering, which
//        only absorption removes, has fallen below e^-25),
//      - homogeneous medium only: |camera - source| + 25 / (sigma_t rho0)
//        (anything farther reaches the camera through optical depth >= 25),
//      - 100 (|camera - source| + 1 / sigma_t) as a last resort (vacuum).
//  * axis: the pre-processed axis, min(reach, first surface along the axis):
//    beams are cut at the first surface, as the paper does.
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "core/estimator.h"
#include "core/scene/scene.h"
#include "render/single_scatter.h"
#include "theory/beam_params.h"

namespace bs::nb {

struct RenderOptions {
  M2Variant m2 = M2Variant::Paper;
  int axis_samples = 4096;
  double axis_length = 0;  // 0 = automatic (see above)
  double psi_th = 1e-4;    // per unit beam power, 1/length^2
  bool tube = true;
  MsReading ms = MsReading::Transport;
  MarchScheme march = MarchScheme::Uniform;
  int steps = 256;  // RunSettings::samples overrides it when non-zero
  // proposed, adaptive march: evaluate the Psi term four nodes at a time
  // (ms_kernel.h) where the CPU has AVX2 + FMA; false = the scalar code
  // throughout (make_proposed_method(false), for benchmarks and tests).
  bool vector = true;
  int pixel_block = 1;            // image-space refinement (pixel_refine.h); 1 = every pixel
  double pixel_tolerance = 0.01;  // relative
};
RenderOptions render_options(const Scene& scene, const RunSettings& settings);  // throws InputError

struct BeamExtent {
  double reach = 0;  // length
  double axis = 0;   // length, <= reach
};
BeamExtent beam_extent(const Scene& scene, const Geometry& geometry, int beam, const RenderOptions& o);

// The part [t0, t1] of [0, t_end] of a ray inside the ball |x - c| <= R; false if empty.
// Inline: called twice per view ray (the reach ball, the tube's ball).
inline bool clip_to_ball(const Ray& r, const Vec3& c, double R, double t_end, double* t0, double* t1) {
  const Vec3 oc = r.o - c;
  const double b = dot(oc, r.d);
  const double q = dot(oc, oc) - R * R;
  const double disc = b * b - q;
  if (!(disc > 0)) return false;
  const double s = std::sqrt(disc);
  // Stable roots of t^2 + 2 b t + q = 0.
  const double ta = b > 0 ? -b - s : -b + s;
  const double tb = ta != 0 ? q / ta : -b;
  const double lo = std::max(0.0, std::min(ta, tb)), hi = std::min(t_end, std::max(ta, tb));
  if (!(hi > lo)) return false;
  *t0 = lo;
  *t1 = hi;
  return true;
}

// Camera ray through the centre of pixel (x, y), ending at the first surface
// (t_end = +inf when it escapes).
struct ViewRay {
  Ray ray;
  double t_end = kInf;
};
ViewRay view_ray(const Camera& cam, const Geometry& geo, int x, int y);

// What `single` and `direct` set up alike: the geometry and, per beam, the
// single-scattering integrand and the extent (the pre-process, timed in
// preprocess_s), then the pencil beams' single scattering splatted onto the
// image (timed apart in splat_s; it belongs to the render).
// Not copyable: each SingleScatter refers to `geometry`.
struct SingleBeams {
  SingleBeams(const Scene& scene, const RenderOptions& opt);
  SingleBeams(const SingleBeams&) = delete;
  SingleBeams& operator=(const SingleBeams&) = delete;
  // Single scattering of every beam into pixel (x, y) along its view ray v,
  // the pencil beams' footprint means included (W/(m^2 sr)).
  double pixel_single(const ViewRay& v, int x, int y, double rel_tol) const;

  const Scene& scene;
  Geometry geometry;
  std::vector<SingleScatter> ss;
  std::vector<BeamExtent> ext;
  std::vector<double> pencil;  // per pixel, row-major
  double preprocess_s = 0, splat_s = 0;
};

}  // namespace bs::nb
