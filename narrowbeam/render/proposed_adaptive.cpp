// The adaptive march of ProposedBeam::render (proposed_beam.h): composite
// Gauss-Legendre (8-node panels, march.h) in variables fitted to each term,
// scalar or four nodes at a time (ms_kernel.h) in the same node order.
#include <cstdint>

#include "render/proposed_beam.h"

namespace bs::nb {

// Single scattering: the equiangular angle over the beam cone's part of the interval.
double ProposedBeam::single_adaptive(const Span& s) const {
  if (!s.cone) return 0.0;
  const EquiangularFrame e = single_.equiangular(s.ray);
  const double th0 = fast_atan2(s.c0 - e.delta, e.h), th1 = fast_atan2(s.c1 - e.delta, e.h);
  if (vector_single_) return single_adaptive_vector(s, e, th0, th1);
  double sum = 0;
  march_gauss(rule_single_, th0, th1, [&](double th, double w) {
    const double sn = std::sin(th), cs = std::cos(th);
    sum += w * e.h / (cs * cs) * single_at(s, e.delta + e.h * sn / cs);
  });
  return sum;
}

// Blocks of up to 64 nodes, four per vector, added in node order.
double ProposedBeam::single_adaptive_vector(const Span& s, const EquiangularFrame& e, double th0, double th1) const {
  constexpr int kBlock = 64;
  double thb[kBlock], wb[kBlock], gb[kBlock];
  const double o3[3] = {s.o.x, s.o.y, s.o.z}, d3[3] = {s.d.x, s.d.y, s.d.z};
  int nb = 0;
  double sum = 0;
  const auto flush = [&] {
    const int n4 = (nb + 3) & ~3;
    for (int i = nb; i < n4; ++i) {  // padding lanes, ignored
      thb[i] = thb[0];
      wb[i] = 0;
    }
    single_nodes_avx2(single_kernel_, o3, d3, e.delta, e.h, thb, wb, n4, gb);
    for (int i = 0; i < nb; ++i) sum += gb[i];
    nb = 0;
  };
  march_gauss(rule_single_, th0, th1, [&](double th, double w) {
    thb[nb] = th;
    wb[nb] = w;
    if (++nb == kBlock) flush();
  });
  if (nb > 0) flush();
  return sum;
}

// Psi term: the asinh variable about the ray's closest approach t_c to the
// axis, on the scale a = max(r_min, beta(z_c)) / sin(gamma) of Psi's core,
// with the 1/r singularity subtracted and integrated in closed form:
//   f = K w(x) / r + (f - K w(x) / r),  x = t - t_c,  K = r f at t_c,
//   r = sqrt(r_min^2 + s^2 x^2) (s = sin gamma),  w = max(0, 1 - x^2 / D^2),
// D = the length over which the camera transmittance falls by e (or the interval).
struct ProposedBeam::Singular {
  double sin2 = 0, sg = 0;   // s^2 and s = sin gamma
  double tc = 0, rc = 0;     // t_c and r_min
  double K = 0;              // r f at t_c; 0 = nothing subtracted
  double D = 0, inv_D = 0;
  double a = 0;              // the asinh variable's scale, length
  double x0 = 0, x1 = 0;     // the closed-form part's x range: [t0 - t_c, t1 - t_c] clipped to [-D, D]
  bool closed = false;       // K > 0 and x1 > x0
  double q0 = 0, q1 = 0;     // r at x0 and x1 (when closed)
  // dA = A(x1) - A(x0) = asinh(this) / s (ms_adaptive).
  double dA_argument() const { return sg * (x1 * q0 - x0 * q1) / (rc * rc); }
  // A node's share of the sum: f minus the singular part K w(x) / r, with r
  // from the Psi evaluation there (the same distance to the axis).
  double regular(double t, double f, double r) const {
    const double x = (t - tc) * inv_D;
    return K > 0 && x * x < 1 && r > 0 ? f - K * (1 - x * x) / r : f;
  }
};

ProposedBeam::Singular ProposedBeam::singular_part(const Span& s) const {
  Singular g;
  const Vec3& o = s.o;
  const Vec3& d = s.d;
  g.sin2 = d.x * d.x + d.y * d.y;
  g.sg = std::sqrt(g.sin2);
  g.tc = -(o.x * d.x + o.y * d.y) / g.sin2;
  const Vec3 qc = o + d * g.tc;
  g.rc = std::hypot(qc.x, qc.y);
  if (g.tc > s.t0 && g.tc < s.t1 && g.rc > 0) {
    const double fc = ms_local(o + d * g.tc, d, s.ray, g.tc, true);
    if (std::isfinite(fc)) g.K = fc * g.rc;
  }
  const double sigma = homogeneous_ ? sigma_t_rho_ : 0.0;
  g.D = std::min(sigma > 0 ? 1.0 / sigma : kInf, s.t1 - s.t0);
  g.inv_D = 1.0 / g.D;
  const double zc = std::clamp(qc.z, params_.dz, std::max(ext_.axis, params_.dz));
  g.a = std::max(std::max(g.rc, params_.at(zc).beta) / g.sg, 1e-9 * (s.t1 - s.t0));
  g.x0 = std::max(s.t0 - g.tc, -g.D);
  g.x1 = std::min(s.t1 - g.tc, g.D);
  g.closed = g.K > 0 && g.x1 > g.x0;
  g.q0 = g.closed ? std::sqrt(g.rc * g.rc + g.sin2 * g.x0 * g.x0) : 0.0;
  g.q1 = g.closed ? std::sqrt(g.rc * g.rc + g.sin2 * g.x1 * g.x1) : 0.0;
  return g;
}

double ProposedBeam::ms_adaptive(const Span& s) const {
  const double sin2 = s.d.x * s.d.x + s.d.y * s.d.y;
  if (sin2 < 1e-12) {  // a ray along the axis: r is constant, no singularity
    double sum = 0;
    march_gauss(rule_ms_, s.t0, s.t1,
                [&](double t, double w) { sum += w * ms_local(s.o + s.d * t, s.d, s.ray, t, true); });
    return sum;
  }
  const Singular g = singular_part(s);
  double dA = 0;  // A(x1) - A(x0), see below
  double sum = vector_ ? ms_nodes_vector(s, g, &dA) : ms_nodes_scalar(s, g, &dA);
  if (g.closed) {
    // int (1 - x^2/D^2) / sqrt(c^2 + s^2 x^2) dx with c = r_min, over x in [t0 - t_c, t1 - t_c] clipped to [-D, D]:
    //   [A(x) - (x q(x) / (2 s^2) - c^2 A(x) / (2 s^2)) / D^2],  A = asinh(s x / c) / s,  q = sqrt(c^2 + s^2 x^2).
    // x0 <= 0 <= x1 (t_c is inside), so A(x1) - A(x0) = asinh(y1 S0 - y0 S1) / s (y = s x / c,
    // S = sqrt(1 + y^2) = q / c) has no cancellation and needs one asinh instead of two.
    const double rc2 = g.rc * g.rc;
    sum += g.K * (dA - ((g.x1 * g.q1 - g.x0 * g.q0) / (2 * g.sin2) - rc2 * dA / (2 * g.sin2)) * (g.inv_D * g.inv_D));
  }
  return sum;
}

double ProposedBeam::ms_nodes_scalar(const Span& s, const Singular& g, double* dA) const {
  double sum = 0;
  march_gauss_asinh(rule_ms_, s.t0, s.t1, g.tc, g.a, [&](double t, double w) {
    double r;
    const double f = ms_local(s.o + s.d * t, s.d, s.ray, t, true, &r);
    sum += w * g.regular(t, f, r);
  });
  if (g.closed) *dA = std::asinh(g.dA_argument()) / g.sg;
  return sum;
}

double ProposedBeam::ms_nodes_vector(const Span& s, const Singular& g, double* dA) const {
  // The three asinh of the set-up in one vector call: the march's ends and dA.
  double as_in[4] = {(s.t0 - g.tc) / g.a, (s.t1 - g.tc) / g.a,
                     g.closed ? g.dA_argument() : 0.0, 0.0};
  double as_out[4];
  asinh_avx2(as_in, as_out, 4);
  for (int i = 0; i < 3; ++i)  // beyond asinh_avx2's range (an axis distance near 0): libm
    if (!(std::abs(as_in[i]) <= 0x1p1000)) as_out[i] = std::asinh(as_in[i]);
  *dA = as_out[2] / g.sg;
  // Nodes in blocks of up to 64, evaluated four at a time, added in node order.
  constexpr int kBlock = 64;
  double tb[kBlock], wb[kBlock], fb[kBlock], rb[kBlock];
  uint8_t special[kBlock];
  const double o3[3] = {s.o.x, s.o.y, s.o.z}, d3[3] = {s.d.x, s.d.y, s.d.z};
  int nb = 0;
  double sum = 0;
  const auto flush = [&] {
    const int n4 = (nb + 3) & ~3;
    for (int i = nb; i < n4; ++i) tb[i] = tb[0];  // padding lanes, ignored
    ms_nodes_avx2(kernel_, o3, d3, tb, n4, fb, rb, special);
    for (int i = 0; i < nb; ++i) {
      if (special[i]) fb[i] = ms_local(s.o + s.d * tb[i], s.d, s.ray, tb[i], true, &rb[i]);
      sum += wb[i] * g.regular(tb[i], fb[i], rb[i]);
    }
    nb = 0;
  };
  march_gauss_asinh_u(rule_ms_, as_out[0], as_out[1], g.tc, g.a, [&](double t, double w) {
    tb[nb] = t;
    wb[nb] = w;
    if (++nb == kBlock) flush();
  });
  if (nb > 0) flush();
  return sum;
}

}  // namespace bs::nb
