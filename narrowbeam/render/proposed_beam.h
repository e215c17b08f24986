#pragma once
// One beam of the proposed method (paper section 4, Eqs. 56-59):
//   I_beam = sum_i exp(-tau(l_i)) sigma_s rho [p(s, s0) I_ri(l_i) + P_MS Psi(z_i, r_i)] delta l,
// with Psi the heuristic distribution (Eq. 58; alpha, beta from the
// pre-process, theory/beam_params.h) times the beam power, P_MS the
// multiply scattered phase function (ms_phase.h, the Eq. 30-33 reading
// written there) and the single-scattering term exactly as "single"
// (single_scatter.h), marched with the same nodes. Psi is 0 outside
// 0 <= z <= axis (the axis is cut at the first surface).
// The marched interval is the hull of the view ray inside the boundary tube
// (boundary_tube.h), or with the tube off the ray inside the reach ball.
// Marching: "uniform" = the paper's equal steps (midpoint rule), both terms
// at the same nodes; "adaptive" = composite 8-node Gauss-Legendre, the single
// term in the equiangular variable, the Psi term in the asinh variable about
// the ray's closest approach to the axis with its 1/r singularity subtracted
// (proposed_beam.cpp), `steps` nodes each (rounded to a multiple of 8 when
// above 8). The single term is marched only where the view ray
// is inside the beam cone psi <= psi_c, exp(-psi_c^2 / (4 B_l)) = 1e-10
// (outside it the beam's intensity is below 1e-10 of its peak).
// With opt.vector (and AVX2 + FMA, a homogeneous medium and the transport
// P_MS) the adaptive march evaluates the Psi term, and with a Gaussian phase
// function, no surfaces and a cone narrower than a hemisphere the single
// term, four nodes at a time
// (ms_kernel.h): the same formulas, tables, nodes and summation order, so the
// result differs from the scalar code by rounding only.
#include <optional>

#include "render/boundary_tube.h"
#include "render/fast_math.h"
#include "render/march.h"
#include "render/ms_kernel.h"
#include "render/ms_phase.h"
#include "render/render_setup.h"
#include "render/single_scatter.h"

namespace bs::nb {

class ProposedBeam {
 public:
  ProposedBeam(const Scene& scene, const Geometry& geometry, int beam, const RenderOptions& opt);
  struct Result {
    double single = 0, multiple = 0;  // radiance, W/(m^2 sr)
    double marched = 0, untruncated = 0;  // lengths of the marched and of the untruncated interval
  };
  Result render(const Ray& ray, double t_end) const;
  // The Psi term's integrand at ray parameter t without the camera
  // transmittance, W/(m^2 sr) per length.
  double ms_in_scatter(const Ray& ray, double t) const;
  // Upper bound on the radiance the tube drops from this ray (boundary_tube.h):
  // int over the untruncated interval minus the hull of
  //   sigma_s rho T(e, x) power Psi_th (p(theta_1) + P_MS(theta_ms)) dt.
  double tube_cut_bound(const Ray& ray, double t_end) const;
  const BeamParams& params() const { return params_; }
  const BoundaryTube& tube() const { return tube_; }
  const BeamExtent& extent() const { return ext_; }
  const std::string& axis_warning() const { return axis_warning_; }  // choose_axis_samples' warning, or ""

 private:
  // P_MS's geometry at beam-frame point q (ms_phase.h): the angle between the
  // view direction and s_hat, and the phase's width argument l, for zeta(z);
  // r2 = q.x^2 + q.y^2 and inv_z = 1/q.z as the caller has them. The one place
  // both the integrand and the tube-cut bound take it from.
  struct MsGeometry {
    double theta, l;
  };
  MsGeometry ms_geometry(const Vec3& q, double r2, double inv_z, const Vec3& d_local, double zeta) const;
  double ms_phase_at(const Vec3& local, const Vec3& d_local, double zeta_z) const;
  // The Psi term's integrand from beam-frame position q and direction d_local,
  // times the camera transmittance T(e, x) when with_T; r_perp (when given)
  // receives the distance sqrt(q.x^2 + q.y^2) to the axis.
  // times_rho = false: without the density factor rho(x) (for the uniform
  // march of layered media, which integrates rho T over each step exactly).
  double ms_local(const Vec3& q, const Vec3& d_local, const Ray& ray, double t, bool with_T,
                  double* r_perp = nullptr, bool times_rho = true) const;
  double cam_transmittance(const Ray& ray, double t) const;
  // Part [c0, c1] of [t0, t1] inside the beam cone; false if none.
  bool cone_interval(const Vec3& o, const Vec3& d, double t0, double t1, double* c0, double* c1) const;

  // One view ray as render() marches it: in the beam frame (origin o,
  // direction d, the ray parameter t unchanged), the marched interval
  // [t0, t1] and, when cone, its part [c0, c1] inside the beam cone.
  struct Span {
    const Ray& ray;
    Vec3 o, d;
    double t0 = 0, t1 = 0;
    bool cone = false;
    double c0 = 0, c1 = 0;
  };
  // render()'s steps: the span (none: nothing to march; res gets the
  // interval lengths), then one march per scheme (proposed_beam.cpp for
  // uniform, proposed_adaptive.cpp for adaptive).
  std::optional<Span> span_of(const Ray& ray, double t_end, Result* res) const;
  bool outside_cone(const Vec3& q) const;  // q in the beam frame
  double single_at(const Span& s, double t) const;  // single scattering times T(e, x) at t
  void march_uniform_layered(const Span& s, Result* res) const;
  void march_uniform(const Span& s, Result* res) const;
  double single_adaptive(const Span& s) const;
  double single_adaptive_vector(const Span& s, const EquiangularFrame& e, double th0, double th1) const;
  // The Psi term's singular part about the ray's closest approach to the axis (proposed_adaptive.cpp).
  struct Singular;
  Singular singular_part(const Span& s) const;
  double ms_adaptive(const Span& s) const;
  double ms_nodes_vector(const Span& s, const Singular& g, double* dA) const;
  double ms_nodes_scalar(const Span& s, const Singular& g, double* dA) const;
  const Scene& scene_;
  const BeamLight& beam_;
  RenderOptions opt_;
  BeamExtent ext_;
  std::string axis_warning_;  // before params_: filled while params_ is made
  BeamParams params_;
  SingleScatter single_;
  MsPhase ms_;
  BoundaryTube tube_;
  // Fast-path copies: node table {zeta, alpha, beta} per axis sample, medium constants.
  std::vector<double> nodes_;
  double inv_dz_ = 0;
  int n_nodes_ = 0;
  bool homogeneous_ = false;
  double rho0_ = 1, sigma_t_rho_ = 0, sigma_t_ = 0;  // sigma_t_ in 1/length
  double sigma_s_power_ = 0;  // sigma_s * beam power, W/length
  const GaussTail& tail_;
  GaussRule rule_ms_, rule_single_;  // adaptive march: Psi term, single term
  double cos_cone_ = -1;  // cos psi_c; -1 = no cone restriction
  // Vector Psi term (ms_kernel.h): homogeneous medium, transport P_MS, AVX2 + FMA, opt.vector.
  bool vector_ = false;
  std::vector<double> axis8_, tail8_;  // the axis and erfc tables in MsKernelData's layout
  MsKernelData kernel_;
  bool vector_single_ = false;  // the single term too (SingleScatter::vector_constants)
  SingleKernelData single_kernel_;
};

}  // namespace bs::nb
