#pragma once
// Single scattering of one beam along a camera ray (Eq. 56 without I_d):
//   L_1 = int sigma_s rho(x) T(e, x) p(wi, -d) I(wi) T(x_l, x) V(x_l, x) / |x - x_l|^2 dt,
// x = e + t d, x_l the beam source, wi = (x - x_l)/|x - x_l| (propagation
// direction, core/physics/phase.h convention), I the beam's radiant intensity (W/sr,
// core/physics/beam.h), V = 1 unless a surface lies between the source and x.
// Radiance is W/(m^2 sr) for the beam's power.
#include "core/physics/equiangular.h"
#include "core/scene/scene.h"
#include "render/ms_kernel.h"

namespace bs::nb {


class SingleScatter {
 public:
  SingleScatter(const Scene& scene, const Geometry& geometry, int beam);
  // Integrand of L_1 at ray parameter t (W/(m^2 sr) per length).
  double integrand(const Ray& ray, double t) const;
  // The same without the camera transmittance T(e, x): light scattered at x
  // into -view_d, W/(m^2 sr) per length.
  double in_scatter(const Vec3& x, const Vec3& view_d) const { return in_scatter_impl(x, view_d, true); }
  // in_scatter / rho(x) (no density factor; defined where rho = 0 or inf):
  // for quadratures that integrate rho T over a step exactly.
  double in_scatter_per_rho(const Vec3& x, const Vec3& view_d) const { return in_scatter_impl(x, view_d, false); }
  // Fast path of T(e, x) * in_scatter for a homogeneous medium (one exp for
  // both transmittances, the beam lobe and a Gaussian phase function): q = x - x_l
  // in the beam frame, d_local the view direction there, t the camera distance of x.
  double homogeneous_integrand(const Vec3& q, const Vec3& d_local, double t) const;
  EquiangularFrame equiangular(const Ray& ray) const;
  // The constants of homogeneous_integrand for the vector march (ms_kernel.h),
  // all but cos_cone; false where that form does not apply (surfaces, a pencil
  // beam, a phase function that is not the Gaussian lobe).
  bool vector_constants(SingleKernelData* k) const;
  // L_1 over [t0, t1] by adaptive Gauss-Kronrod in the equiangular angle, with
  // panel breaks at the beam's peak and the phase function's forward peak.
  // rel_tol is relative to the result.
  double integrate(const Ray& ray, double t0, double t1, double rel_tol = 1e-7) const;

 private:
  double in_scatter_impl(const Vec3& x, const Vec3& view_d, bool times_rho) const;
  const Scene& scene_;
  const Geometry& geometry_;
  const BeamLight& beam_;
  double sigma_b_ = 0;  // rms angle per axis of the beam, sqrt(2 B_l), rad
  double sigma_p_ = 0;  // rms angle per axis of the phase function, sqrt(2 B), rad
  double sigma_t_rho_ = 0, sigma_s_rho_ = 0;  // homogeneous coefficients, 1/length
  double lobe_k_ = 0, lobe_c_ = 0;  // I(psi) = lobe_c exp(-lobe_k psi^2), W/sr
  double phase_k_ = 0, phase_c_ = 0;  // Gaussian phase: p = phase_c exp(-phase_k theta^2), 1/sr; phase_k = 0 otherwise
};

}  // namespace bs::nb
