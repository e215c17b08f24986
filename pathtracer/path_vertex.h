#pragma once
// A vertex of a camera subpath (integrator.cpp) as the strategies that
// connect it to a beam see it, and the record of the camera path's medium
// vertices that the whole-path MIS of path_mis.h reads.
#include "pathtracer/guided_direction.h"
#include "pathtracer/path_mis.h"
#include "pathtracer/tracing_context.h"

namespace bs::pt {

struct PathVertex {
  enum class Kind { Camera, Medium, Surface };
  Kind kind = Kind::Camera;
  Vec3 x;
  Vec3 n;             // surface: unit normal on the side the path arrived from
  double albedo = 0;  // surface: diffuse reflectance
  Vec3 wo;            // propagation direction of the light leaving x toward the previous vertex
  double beta = 1;    // path throughput up to x, including x's albedo, excluding its directional factor
  double q = 1;       // probability that the path continues from x (0: it ends here)
  int depth = 0;      // scattering events up to and including x (0: the camera)
  GuidedDirection gd; // medium: the camera walk's direction density at x (phase only when gd.g is null)

  // Directional factor toward path direction w (phase value or BRDF x cosine); 1 at the camera.
  double f(const Vec3& w, const PhaseFunction& p) const {
    if (kind == Kind::Medium) return p.eval(-w, wo);
    if (kind == Kind::Surface) return std::max(0.0, dot(n, w)) * albedo / kPi;
    return 1.0;
  }
  // Density of the direction sampling at x (solid angle).
  double pdir(const Vec3& w, const PhaseFunction& p) const {
    if (kind == Kind::Medium) return gd.pdf(w, p.eval(-w, wo));
    if (kind == Kind::Surface) return std::max(0.0, dot(n, w)) / kPi;
    return 1.0;
  }
  double tmin() const { return kind == Kind::Surface ? surface_eps(x) : 0.0; }
  // The same for a medium vertex given the phase value p.eval(-w, wo) = f(w).
  double pdir_medium(const Vec3& w, double phase_value) const { return gd.pdf(w, phase_value); }
  // A medium vertex as a camera path would hold it (what the light side needs
  // for MIS densities; Integrator::medium_vertex adds the guide).
  static PathVertex medium(const Vec3& x, const Vec3& wo) {
    PathVertex v;
    v.kind = Kind::Medium;
    v.x = x;
    v.wo = wo;
    return v;
  }
};

// The camera path's medium vertices x_1 .. x_n, for path_mis.h: on each
// vertex its forward density pc (as the camera walk sampled it) and, once the
// walk has left the next vertex, its reverse density pl (as a light walk
// through the same vertices would).
struct CameraPath {
  struct Rec {
    double sr = 0;      // sigma_t rho(x_m), 1/length
    double T_back = 0;  // T(x_{m-1}, x_m)
    double d_back = 0;  // |x_m - x_{m-1}|
    double pc = 0;      // the camera walk's density of x_m (path_mis.h pc_m)
    double pdir = 0;    // the camera walk's density of the direction sampled at x_m (toward x_{m+1}), 1/sr
    double phase = 0;   // the phase value of that direction: the light walk's density of the reverse one
    double pl = 0;      // pl_m when x_{m+1} and x_{m+2} are camera vertices too (set with rec[m + 1].phase)
  };
  Rec rec[kMaxMisVertices + 1];  // rec[m] for the vertices x_m recorded so far (m = depth)
  bool active = false;  // every vertex so far is in the medium and the record is complete
  double F = 0;         // n_L A cos^3 of the camera ray (path_mis.h)
  // Records the direction sampled at x_m (pdir, its phase value), and with it
  // the reverse density of x_{m-1}.
  void set_direction(int m, double pdir, double phase) {
    rec[m].pdir = pdir;
    rec[m].phase = phase;
    if (m >= 2) rec[m - 1].pl = vertex_density(phase, rec[m - 1].sr, rec[m].T_back, rec[m].d_back);
  }
  // below[m]: sum over the techniques u < m of p_u / p_m, from the fixed
  // densities only, for paths of at most kMaxJoinVertices events (all X
  // allowed); valid for m < n_below.
  double below[kMaxJoinVertices + 1];
  int n_below = 0;
  // Makes below[] valid up to m = i - 2 (the joins of x_i read it).
  void extend_below(int i) {
    if (n_below == 0) {
      below[0] = 0;
      n_below = 1;
    }
    for (int m = n_below; m <= i - 2; m = ++n_below) {
      const double a = m == 1 ? (F > 0 ? 1.0 : 0.0) : 1.0;
      const double inv_step = (m == 1 ? F : 1.0) * rec[m].pl / rec[m].pc;
      below[m] = (below[m - 1] + a) * inv_step;
    }
  }
};

}  // namespace bs::pt
