#include "render/single_scatter.h"

#include <algorithm>
#include <vector>

#include "core/util/quadrature.h"
#include "render/fast_math.h"

namespace bs::nb {

SingleScatter::SingleScatter(const Scene& scene, const Geometry& geometry, int beam)
    : scene_(scene), geometry_(geometry), beam_(scene.beams[beam]) {
  sigma_b_ = beam_.sigma_angle();
  sigma_p_ = std::sqrt(2.0 * std::max(scene.phase->equivalent_B(), 0.0));
  sigma_t_rho_ = scene.medium.sigma_t * scene.medium.density.rho0;
  sigma_s_rho_ = scene.medium.sigma_s * scene.medium.density.rho0;
  if (const GaussianLobe* l = beam_.lobe()) {
    lobe_k_ = 1.0 / (4.0 * l->B());
    lobe_c_ = beam_.power() / l->normalization();
  }
  // The Gaussian phase function is the lobe exp(-theta^2 / (4B)) / N(B)
  // (core/physics/gaussian_lobe.h); confirm by value before folding it into one exp.
  if (scene.phase->name() == "gaussian") {
    const GaussianLobe p(scene.phase->equivalent_B());
    bool same = true;
    for (double th : {0.0, 1e-3, 0.1, 0.5, 1.0, 2.0, kPi})
      same = same && std::abs(p.eval_theta(th) - scene.phase->eval_theta(th)) <= 1e-14 * p.eval_theta(th) + 1e-300;
    if (same) {
      phase_k_ = 1.0 / (4.0 * p.B());
      phase_c_ = 1.0 / p.normalization();
    }
  }
}

double SingleScatter::homogeneous_integrand(const Vec3& q, const Vec3& d_local, double t) const {
  if (beam_.is_delta()) return 0.0;
  const double dist2 = dot(q, q);
  if (!(dist2 > 0)) return 0.0;
  const double dist = std::sqrt(dist2), inv_dist = 1.0 / dist;
  const Vec3 wi = q * inv_dist;
  const double psi = angle_atan2(std::sqrt(q.x * q.x + q.y * q.y), q.z);
  const double theta = angle_atan2(length(cross(wi, d_local)), -dot(wi, d_local));  // angle(wi, -d)
  if (!geometry_.empty() &&
      geometry_.occluded(Ray{beam_.position(), beam_.frame().to_world(wi)}, 0.0, dist * (1.0 - 1e-9)))
    return 0.0;
  const double tail = -sigma_t_rho_ * (t + dist) - lobe_k_ * psi * psi;
  const double c = sigma_s_rho_ * lobe_c_ * inv_dist * inv_dist;
  // A Gaussian phase function joins the exp (p = exp(-theta^2 k_p) / N_p, see the constructor).
  if (phase_k_ > 0) return c * phase_c_ * fast_exp(tail - phase_k_ * theta * theta);
  return c * fast_exp(tail) * scene_.phase->eval_theta(theta);
}

bool SingleScatter::vector_constants(SingleKernelData* k) const {
  if (beam_.is_delta() || !geometry_.empty() || !(phase_k_ > 0) || !beam_.lobe()) return false;
  k->sigma_t_rho = sigma_t_rho_;
  k->c = sigma_s_rho_ * lobe_c_ * phase_c_;
  k->lobe_k = lobe_k_;
  k->phase_k = phase_k_;
  return true;
}

double SingleScatter::integrand(const Ray& ray, double t) const {
  const double L = in_scatter(ray.at(t), ray.d);
  return L > 0 ? L * scene_.medium.transmittance(ray, 0.0, t) : 0.0;
}

double SingleScatter::in_scatter_impl(const Vec3& x, const Vec3& view_d, bool times_rho) const {
  if (beam_.is_delta()) return 0.0;  // a pencil beam is a line of measure zero for a point-sampled ray
  const Medium& m = scene_.medium;
  const double rho = times_rho ? m.rho(x) : 1.0;
  if (!(rho > 0) || !(m.sigma_s > 0)) return 0.0;
  Vec3 wi = x - beam_.position();
  const double dist2 = dot(wi, wi);
  if (!(dist2 > 0)) return 0.0;
  const double dist = std::sqrt(dist2);
  wi = wi / dist;
  const double I = beam_.intensity(wi);
  if (!(I > 0)) return 0.0;
  const Ray light{beam_.position(), wi};
  if (!geometry_.empty() && geometry_.occluded(light, 0.0, dist * (1.0 - 1e-9))) return 0.0;
  const double T_l = std::exp(-m.sigma_t * m.column(light, 0.0, dist));
  return m.sigma_s * rho * T_l * scene_.phase->eval(wi, -view_d) * I / dist2;
}

EquiangularFrame SingleScatter::equiangular(const Ray& ray) const {
  EquiangularFrame e = EquiangularFrame::about(ray, beam_.position());
  // A ray through the source itself sees an infinite integrand; keep h > 0.
  e.h = std::max(e.h, 1e-10 * (1.0 + std::abs(e.delta)));
  return e;
}

double SingleScatter::integrate(const Ray& ray, double t0, double t1, double rel_tol) const {
  if (!(t1 > t0) || beam_.is_delta()) return 0.0;
  const EquiangularFrame e = equiangular(ray);
  const double ta = e.theta(t0), tb = e.theta(t1);
  std::vector<double> br{ta, tb};
  for (int k = 1; k < 8; ++k) br.push_back(ta + (tb - ta) * k / 8.0);
  // Where the ray passes closest (in angle seen from the source) to the beam axis.
  const Vec3 n = e.foot / e.h;
  const double th_star = std::atan2(dot(ray.d, beam_.direction()), dot(n, beam_.direction()));
  for (double k : {-8.0, -4.0, -2.0, -1.0, 0.0, 1.0, 2.0, 4.0, 8.0}) br.push_back(th_star + k * sigma_b_);
  // The phase function's forward peak lies at theta = -pi/2 (light heading for the camera).
  for (double k : {0.5, 1.0, 2.0, 4.0, 8.0}) br.push_back(-0.5 * kPi + k * sigma_p_);
  std::vector<double> cut;
  for (double b : br)
    if (b >= ta && b <= tb) cut.push_back(b);
  std::sort(cut.begin(), cut.end());
  cut.erase(std::unique(cut.begin(), cut.end(), [](double a, double b) { return b - a < 1e-14; }), cut.end());
  const auto f = [&](double th) { return integrand(ray, e.t_of(th)) * e.dt_dtheta(th); };
  double estimate = 0;
  for (size_t i = 0; i + 1 < cut.size(); ++i) estimate += bs::integrate(f, cut[i], cut[i + 1], 1e-3, 0.0, 20).value;
  if (!(estimate > 0)) return 0.0;
  const double abs_tol = rel_tol * estimate / static_cast<double>(cut.size());
  double sum = 0;
  for (size_t i = 0; i + 1 < cut.size(); ++i) sum += bs::integrate(f, cut[i], cut[i + 1], rel_tol, abs_tol, 2000).value;
  return sum;
}

}  // namespace bs::nb
