#include "render/proposed_beam.h"

#include "core/util/quadrature.h"
#include "render/march.h"
#include "render/quadratic.h"

namespace bs::nb {

namespace {
// T f for a camera transmittance T and an in-scattering term f that carries
// rho: rho T -> 0 as rho -> inf (T falls like exp(-c rho)), so where the
// density overflows (an exponential of scale height 1e-300: rho = inf, T = 0)
// the term is its limit 0, never inf * 0 = NaN. Finite f > 0 gives T * f exactly.
inline double attenuated(double T, double f) { return T > 0 && f > 0 && f < kInf ? T * f : 0.0; }

BeamParams make_params(const Scene& scene, int beam, const RenderOptions& opt, const BeamExtent& ext,
                       std::string* warning) {
  const AxisMedium m = axis_medium(scene, beam);
  const AxisSampling a = choose_axis_samples(m, opt.axis_samples, ext.axis);  // beam_params.h, issue 16 item 15
  *warning = a.warning;
  return compute_beam_params(m, a.samples, ext.axis, opt.m2, opt.psi_th);
}
}  // namespace

ProposedBeam::ProposedBeam(const Scene& scene, const Geometry& geometry, int beam, const RenderOptions& opt)
    : scene_(scene),
      beam_(scene.beams[beam]),
      opt_(opt),
      ext_(beam_extent(scene, geometry, beam, opt)),
      params_(make_params(scene, beam, opt, ext_, &axis_warning_)),
      single_(scene, geometry, beam),
      ms_(opt.ms, *scene.phase, scene.medium.sigma_s),
      tube_(beam_, params_, scene.medium, opt.psi_th),
      tail_(gauss_tail()) {
  n_nodes_ = static_cast<int>(params_.z.size());
  nodes_.resize(3 * static_cast<size_t>(n_nodes_));
  for (int i = 0; i < n_nodes_; ++i) {
    nodes_[3 * i] = params_.zeta[i];
    nodes_[3 * i + 1] = params_.alpha[i];
    nodes_[3 * i + 2] = params_.beta[i];
  }
  inv_dz_ = params_.dz > 0 ? 1.0 / params_.dz : 0.0;
  const Medium& m = scene.medium;
  homogeneous_ = m.homogeneous();
  rho0_ = m.density.rho0;
  sigma_t_rho_ = m.sigma_t * rho0_;
  sigma_t_ = m.sigma_t;
  sigma_s_power_ = m.sigma_s * beam_.power();
  const int n = opt.steps;
  rule_ms_ = gauss_rule(n);
  rule_single_ = gauss_rule(std::max(2, n / 2));  // the single term gets half the nodes (its cone interval is short)
  vector_ = opt.vector && cpu_has_avx2_fma() && homogeneous_ && opt.ms == MsReading::Transport && n_nodes_ >= 2 &&
            rho0_ > 0;
  if (vector_) {
    axis8_.assign(8 * static_cast<size_t>(n_nodes_ - 1), 0.0);
    for (int i = 0; i + 1 < n_nodes_; ++i)
      for (int j = 0; j < 6; ++j) axis8_[8 * static_cast<size_t>(i) + j] = nodes_[3 * static_cast<size_t>(i) + j];
    kernel_.axis = axis8_.data();
    kernel_.intervals = n_nodes_ - 1;
    kernel_.inv_dz = inv_dz_;
    kernel_.axis_length = ext_.axis;
    kernel_.sigma_s_power_rho = sigma_s_power_ * rho0_;
    kernel_.sigma_t_rho = sigma_t_rho_;
    kernel_.ms_factor = ms_.factor();
    tail8_.assign(8 * static_cast<size_t>(GaussTail::kPieces), 0.0);
    for (int i = 0; i < GaussTail::kPieces; ++i)
      for (int j = 0; j < 6; ++j) tail8_[8 * static_cast<size_t>(i) + j] = tail_.coefficients()[6 * i + j];
    kernel_.tail = tail8_.data();
    kernel_.tail_pieces = GaussTail::kPieces;
    kernel_.tail_inv_h = GaussTail::kInvH;
    kernel_.tail_xmax = GaussTail::kXmax;
    kernel_.norm = ms_.norm_table().data();
    kernel_.norm_size = static_cast<int>(ms_.norm_table().size());
    kernel_.u_min = MsPhase::u_min();
  }
  if (!beam_.is_delta()) {
    const double psi_c = beam_.cone_angle(std::log(1e10));
    cos_cone_ = psi_c < kPi ? std::cos(psi_c) : -1.0;
  }
  vector_single_ = vector_ && cos_cone_ > 0 && single_.vector_constants(&single_kernel_);
  single_kernel_.cos_cone = cos_cone_;
}

double ProposedBeam::cam_transmittance(const Ray& ray, double t) const {
  return homogeneous_ ? std::exp(-sigma_t_rho_ * t) : scene_.medium.transmittance(ray, 0.0, t);
}

bool ProposedBeam::cone_interval(const Vec3& o, const Vec3& d, double t0, double t1, double* c0, double* c1) const {
  if (beam_.is_delta()) return false;
  if (cos_cone_ <= 0) {  // a cone wider than a hemisphere: no restriction
    *c0 = t0;
    *c1 = t1;
    return true;
  }
  // Forward nappe: z(t) >= 0 and z^2 >= c^2 |q|^2.
  if (std::abs(d.z) > 0) {
    const double tz = -o.z / d.z;
    if (d.z > 0) t0 = std::max(t0, tz);
    else t1 = std::min(t1, tz);
  } else if (o.z < 0) {
    return false;
  }
  if (!(t1 > t0)) return false;
  const double c2 = cos_cone_ * cos_cone_;
  const double A = c2 * dot(d, d) - d.z * d.z, B = 2 * (c2 * dot(o, d) - o.z * d.z), C = c2 * dot(o, o) - o.z * o.z;
  return quadratic_nonpositive(A, B, C, t0, t1, c0, c1);
}

double ProposedBeam::ms_local(const Vec3& q, const Vec3& d_local, const Ray& ray, double t, bool with_T,
                              double* r_perp, bool times_rho) const {
  const double z = q.z;
  const double r2 = q.x * q.x + q.y * q.y;
  if (r_perp) *r_perp = std::sqrt(r2);
  if (!(z > 0) || z > ext_.axis || n_nodes_ < 2) return 0.0;
  const double rho = !times_rho ? 1.0 : homogeneous_ ? rho0_ : scene_.medium.rho(ray.at(t));
  if (!(rho > 0)) return 0.0;
  const double u = z * inv_dz_;
  const int k = std::min(static_cast<int>(u), n_nodes_ - 2);
  const double f = u - k;
  const double* a = &nodes_[3 * static_cast<size_t>(k)];
  const double zeta = a[0] + f * (a[3] - a[0]), alpha = a[1] + f * (a[4] - a[1]), beta = a[2] + f * (a[5] - a[2]);
  if (!(alpha > 0) || !(beta > 0)) return 0.0;
  const double r = std::max(r_perp ? *r_perp : std::sqrt(r2), 1e-9 * beta);  // Psi ~ 1/r: never sample r = 0
  // Psi = alpha / r G(r / (sqrt(2) beta)), G = erfc / 2 = exp(-x^2) E(x): the
  // exp(-x^2) joins the one exp of P_MS and the transmittance (fast_math.h).
  // 1/r, 1/beta, 1/z from one division (two fewer per node).
  double inv_r, inv_beta, inv_z;
  const double rbz = r * beta * z;
  if (rbz > 1e-250 && rbz < 1e250) {
    const double inv = 1.0 / rbz;
    inv_r = inv * (beta * z);
    inv_beta = inv * (r * z);
    inv_z = inv * (r * beta);
  } else {
    inv_r = 1.0 / r;
    inv_beta = 1.0 / beta;
    inv_z = 1.0 / z;
  }
  const double x = r * inv_beta * 0.70710678118654752440;
  double log_g = 0, g_scaled;
  if (x <= GaussTail::kXmax) {
    log_g = -x * x;
    g_scaled = tail_.scaled(x);
  } else {
    g_scaled = 0.5 * std::erfc(x);
  }
  const auto [theta, l] = ms_geometry(q, r2, inv_z, d_local, zeta);
  const double c = sigma_s_power_ * rho * alpha * inv_r * g_scaled;
  if (!with_T) return c * ms_.eval_scaled(theta, l, log_g);
  if (homogeneous_) return c * ms_.eval_scaled(theta, l, log_g - sigma_t_rho_ * t);
  return attenuated(cam_transmittance(ray, t), c * ms_.eval_scaled(theta, l, log_g));
}

ProposedBeam::MsGeometry ProposedBeam::ms_geometry(const Vec3& q, double r2, double inv_z, const Vec3& d_local,
                                                   double zeta) const {
  // P_MS about s_hat = (r_hat - r_z)/|..|, r_z = z/3 on the axis (ms_phase.h).
  const Vec3 v{q.x, q.y, q.z * (2.0 / 3.0)};
  const double vlen = std::sqrt(r2 + v.z * v.z);
  return {angle_atan2(length(cross(v, d_local)), -dot(v, d_local)), ms_.factor() * zeta * (q.z * (1.0 / 3.0) + vlen) * inv_z};
}

double ProposedBeam::ms_phase_at(const Vec3& q, const Vec3& d_local, double zeta_z) const {
  if (!(q.z > 0)) return 0.0;
  const auto [theta, l] = ms_geometry(q, q.x * q.x + q.y * q.y, 1.0 / q.z, d_local, zeta_z);
  return ms_.eval(theta, l);
}

double ProposedBeam::ms_in_scatter(const Ray& ray, double t) const {
  const Frame& fr = beam_.frame();
  return ms_local(fr.to_local(ray.at(t) - beam_.position()), fr.to_local(ray.d), ray, t, false);
}

ProposedBeam::Result ProposedBeam::render(const Ray& ray, double t_end) const {
  Result res;
  const std::optional<Span> s = span_of(ray, t_end, &res);
  if (!s) return res;
  if (opt_.march == MarchScheme::Uniform && !homogeneous_ && sigma_t_ > 0) {
    march_uniform_layered(*s, &res);
  } else if (opt_.march == MarchScheme::Uniform) {
    march_uniform(*s, &res);
  } else {
    res.single = single_adaptive(*s);
    res.multiple = ms_adaptive(*s);
  }
  return res;
}

std::optional<ProposedBeam::Span> ProposedBeam::span_of(const Ray& ray, double t_end, Result* res) const {
  double a0, a1;
  if (!clip_to_ball(ray, beam_.position(), ext_.reach, t_end, &a0, &a1)) return std::nullopt;
  res->untruncated = a1 - a0;
  const Frame& fr = beam_.frame();
  Span s{ray, fr.to_local(ray.o - beam_.position()), fr.to_local(ray.d)};
  s.t0 = a0;
  s.t1 = a1;
  if (opt_.tube) {
    if (!tube_.hull_local(s.o, s.d, a1, &s.t0, &s.t1)) return std::nullopt;
    s.t0 = std::max(s.t0, a0);
    if (!(s.t1 > s.t0)) return std::nullopt;
  }
  res->marched = s.t1 - s.t0;
  s.cone = cone_interval(s.o, s.d, s.t0, s.t1, &s.c0, &s.c1);
  return s;
}

// Outside the beam cone: q.z <= cos_cone |q| (squared when cos_cone > 0: no sqrt).
bool ProposedBeam::outside_cone(const Vec3& q) const {
  return cos_cone_ > 0 ? q.z <= 0 || q.z * q.z <= cos_cone_ * cos_cone_ * dot(q, q) : q.z <= cos_cone_ * length(q);
}

double ProposedBeam::single_at(const Span& s, double t) const {
  const Vec3 q = s.o + s.d * t;
  if (outside_cone(q)) return 0.0;
  if (homogeneous_) return single_.homogeneous_integrand(q, s.d, t);
  const double T = cam_transmittance(s.ray, t);
  return T > 0 ? attenuated(T, single_.in_scatter(s.ray.at(t), s.ray.d)) : 0.0;
}

// Layered media: int_step sigma_s rho T f dt = (sigma_s / sigma_t) (T(a) - T(b)) f(mid),
// exact for f constant over the step, so a layer thinner than a step (a
// scale height of 1e-300: rho = 0 or inf) gives its limit, albedo f at
// the layer, instead of rho T = inf * 0 at the nodes.
void ProposedBeam::march_uniform_layered(const Span& s, Result* res) const {
  const int n = opt_.steps;
  const double w = (s.t1 - s.t0) / n;
  double Ta = cam_transmittance(s.ray, s.t0);
  for (int i = 0; i < n && Ta > 0; ++i) {
    const double t = s.t0 + (i + 0.5) * w;
    const double Tb = cam_transmittance(s.ray, s.t0 + (i + 1) * w);
    const double mass = (Ta - Tb) / sigma_t_;  // int_step rho T dt, length
    Ta = Tb;
    if (!(mass > 0)) continue;
    if (s.cone && t >= s.c0 && t <= s.c1 && !outside_cone(s.o + s.d * t))
      res->single += attenuated(mass, single_.in_scatter_per_rho(s.ray.at(t), s.ray.d));
    res->multiple += attenuated(mass, ms_local(s.o + s.d * t, s.d, s.ray, t, false, nullptr, false));
  }
}

// Equal steps; in a homogeneous medium T(e, x) advances by one factor per step.
void ProposedBeam::march_uniform(const Span& s, Result* res) const {
  const int n = opt_.steps;
  const double w = (s.t1 - s.t0) / n;
  const double step_T = homogeneous_ ? std::exp(-sigma_t_rho_ * w) : 0.0;
  double T = homogeneous_ ? std::exp(-sigma_t_rho_ * (s.t0 + 0.5 * w)) : 0.0;
  for (int i = 0; i < n; ++i) {
    const double t = s.t0 + (i + 0.5) * w;
    const double wt = w * (homogeneous_ ? T : cam_transmittance(s.ray, t));
    if (s.cone && t >= s.c0 && t <= s.c1) res->single += w * single_at(s, t);
    if (wt > 0) res->multiple += attenuated(wt, ms_local(s.o + s.d * t, s.d, s.ray, t, false));
    T *= step_T;
  }
}

double ProposedBeam::tube_cut_bound(const Ray& ray, double t_end) const {
  double a0, a1, t0, t1;
  if (!clip_to_ball(ray, beam_.position(), ext_.reach, t_end, &a0, &a1)) return 0.0;
  if (!tube_.hull(ray, a1, &t0, &t1)) t0 = t1 = a1;
  const Medium& m = scene_.medium;
  const Frame& fr = beam_.frame();
  const Vec3 d_local = fr.to_local(ray.d);
  const auto f = [&](double t) {
    const Vec3 x = ray.at(t);
    const double rho = m.rho(x);
    if (!(rho > 0)) return 0.0;
    const Vec3 wi = normalize(x - beam_.position());
    double phase = scene_.phase->eval(wi, -ray.d);
    const Vec3 q = fr.to_local(x - beam_.position());
    if (q.z > 0 && q.z <= ext_.axis) phase += ms_phase_at(q, d_local, params_.at(q.z).zeta);
    return m.sigma_s * rho * m.transmittance(ray, 0.0, t) * beam_.power() * opt_.psi_th * phase;
  };
  double sum = 0;
  if (t0 > a0) sum += integrate(f, a0, t0, 1e-4, 0.0, 2000).value;
  if (a1 > t1) sum += integrate(f, t1, a1, 1e-4, 0.0, 2000).value;
  return sum;
}

}  // namespace bs::nb
