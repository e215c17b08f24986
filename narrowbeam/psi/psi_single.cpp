// `single`: the fluence of once-scattered light, computed deterministically in
// 3-D with the scene's own beam lobe and phase function on the sphere, i.e.
// the expectation of photon counting's order-1 track-length tally:
//   phi1(x) = int dw f_l(w) int_0^inf dt S_w(t) p(angle(w, x - y)) T(y, x) / |x - y|^2,
//   y = source + t w, S_w(t) = sigma_s rho(y) exp(-sigma_t zeta(source, y)),
// f_l the beam's radiant intensity per unit power (1/sr; a delta for B_l = 0),
// T(y, x) = exp(-sigma_t zeta(y, x)). (dy = t^2 dt dw cancels the 1/t^2 of the
// direct light.) First-scattering points fill the beam's cone, not only its axis.
//
// Coordinates that remove both singularities:
//  * along each line y = t w, t = t_f - rho_w tan(gamma) with t_f = x . w and
//    rho_w the distance of x from the line: dt / |x - y|^2 = dgamma / rho_w and
//    the scattering angle is pi/2 - gamma;
//  * directions w in polar angles (beta, chi) about x^ (x seen from the source):
//    rho_w = |x| sin(beta) cancels the solid-angle factor sin(beta).
// Hence phi1(x) = (1/|x|) int dchi int dbeta f_l(w) Lambda(w), Lambda = int dgamma
// S_w(t) p(pi/2 - gamma) T(y, x), a bounded integrand; for a pencil beam
// r phi1 = Lambda(axis) (the 1/r of the axis is carried by the area weight).
// In a homogeneous medium Lambda depends on w only through beta (the line's
// foot tf = |x| cos(beta) and distance rho_w = |x| sin(beta)), so the chi
// integral acts on the beam lobe alone and is done once per beta node
// (lobe_ring): one line integral per beta node instead of one per (beta, chi)
// node. Layered and bounded media take the general path (r_phi1), where
// Lambda also depends on mu = w . axis and is interpolated in mu per beta node.
// Bin average: (1/V) int r phi1 dr dz (dphi), Gauss-Legendre in z and r,
// adaptive in r on the axis bin (light concentrated within z sqrt(B) of the axis).
#include <algorithm>
#include <cmath>
#include <vector>

#include "core/util/parallel.h"
#include "core/util/quadrature.h"
#include "gk_adaptive.h"
#include "layer_column.h"
#include "psi_model.h"

namespace bs::nb {
namespace {

constexpr double kGammaTol = 1e-7;   // relative tolerance of each point's line integrals (see r_phi1)
constexpr double kBetaTol = 1e-4;    // homogeneous media: relative tolerance of the beta integral
constexpr double kLineTolH = 1e-4;   // homogeneous media: relative tolerance of each line integral
constexpr double kChebTol = 1e-5;    // layered media: tolerance of the mu interpolation (share of each point's total)
constexpr int kChebMax = 32;         // layered media: largest interpolation degree in mu
constexpr double kLobeTol = 1e-5;    // relative tolerance of the lobe's ring integral (cheap)
constexpr int kNz = 4, kNr = 4;      // Gauss-Legendre nodes per bin panel (z, r)
constexpr int kGradedZ = 4;          // geometric panels toward the source in the first z bin
constexpr int kNbeta = 8;            // Gauss-Legendre nodes per beta panel (2 panels)
constexpr int kNchi = 10;            // Gauss-Legendre nodes per chi panel
constexpr int kNphi = 8;             // at most this many azimuths of x (only for media not symmetric about the beam)
constexpr int kNphiArc = 4;          // Gauss-Legendre azimuths of x per arc between layer-boundary crossings
constexpr double kPhiTol = 1e-5;     // 4 azimuths suffice where they agree with 2 to this (relative)
constexpr double kTauCut = 40;       // lines are cut this optical depth beyond x (e^-40 relative)
constexpr double kLobeCut = 25;      // lobe exp(-theta^2/(4 B_l)) below e^-25 is dropped

// Angular width of the forward peak, rad: sqrt(<theta^2>) = 2 sqrt(B) for the
// Gaussian, ~ 1 - g for a peaked HG (whose equivalent_B overstates the peak width).
double phase_width(const PhaseFunction& p) {
  return std::max(1e-12, std::min(2 * std::sqrt(p.equivalent_B()), 1 - p.mean_cosine()));
}

struct Geometry {
  const BeamLight* beam = nullptr;
  const Medium* med = nullptr;
  const PhaseFunction* phase = nullptr;
  bool axisymmetric = false;
  bool homogeneous = false;     // constant density, unbounded: closed-form exponentials
  double sig_t = 0, sig_s = 0;  // homogeneous: sigma_t rho0, sigma_s rho0, 1/length
  double wp = 0;                // phase_width, rad
  std::vector<double> knots_h;  // layer coordinates where rho jumps or kinks (table knots, slab bounds), length
  double h0 = 0;                // layer coordinate of the source, length
};

Geometry make_geometry(const Scene& s, const BeamLight& b) {
  Geometry g;
  g.beam = &b;
  g.med = &s.medium;
  g.phase = s.phase.get();
  const DensityProfile& dp = s.medium.density;
  g.homogeneous = dp.homogeneous();
  g.axisymmetric = g.homogeneous || std::abs(std::abs(dot(dp.axis, b.direction())) - 1.0) < 1e-12;
  g.sig_t = s.medium.sigma_t * dp.rho0;
  g.sig_s = s.medium.sigma_s * dp.rho0;
  g.wp = phase_width(*s.phase);
  g.h0 = dot(b.position(), dp.axis);
  if (dp.kind == DensityProfile::Kind::Table) g.knots_h = dp.knot_h;
  if (std::isfinite(dp.h_min)) g.knots_h.push_back(dp.h_min);
  if (std::isfinite(dp.h_max)) g.knots_h.push_back(dp.h_max);
  return g;
}

struct LineValue { double value = 0, error = 0; };

// Lambda = int dgamma S(t) p(pi/2 - gamma) T for the line from the source with
// foot tf and distance rho_w of x (t = tf - rho_w tan gamma), integrand f(gamma).
// Breakpoints (so that no panel holds a jump or an unresolved peak): where the
// scattering angle leaves a sharp forward peak of the phase function, the
// closest approach (gamma = 0) when T peaks there (sig_t rho_w > 2), one mean
// free path beyond the foot when that decay is squeezed toward -pi/2
// (sig_t rho_w < 1/4), and every density knot the line crosses (t_knots: the
// layer boundaries, where S and T have jumps or kinks; the 1e6 density jump
// stalled the quadrature without them: panels kept bisecting the jump).
template <class F>
LineValue integrate_line(const Geometry& g, F&& f, double tf, double rho_w, double g_lo, double g_hi, double sig_t,
                         const std::vector<double>& t_knots, double rel_tol, double abs_tol) {
  std::vector<double> cuts;
  cuts.reserve(8 + t_knots.size());
  cuts.push_back(g_lo);
  cuts.push_back(g_hi);
  auto add = [&](double c) { if (c > g_lo && c < g_hi) cuts.push_back(c); };
  if (g.wp < 0.25) add(g_hi - 6 * g.wp);      // a sharp forward peak
  if (sig_t * rho_w > 2) add(0.0);            // T = exp(-sig_t rho_w / cos gamma) peaks at gamma = 0
  else if (sig_t * rho_w < 0.25) add(-std::atan(1 / (sig_t * rho_w)));  // the e^-sig_t (t - tf) decay, squeezed toward -pi/2
  for (double tk : t_knots) add(std::atan2(tf - tk, rho_w));
  std::sort(cuts.begin(), cuts.end());
  // Knot pairs a hair apart (a table "jump" is two knots 1e-9 apart) would
  // each cost a 15-point panel on a sliver: keep one cut per cluster.
  const double merge = 1e-9 * (g_hi - g_lo);
  size_t kept = 1;
  for (size_t k = 1; k < cuts.size(); ++k)
    if (cuts[k] - cuts[kept - 1] > merge || k + 1 == cuts.size()) cuts[kept++] = cuts[k];
  cuts.resize(kept);
  cuts.back() = g_hi;
  const auto q = integrate_gk(f, cuts.data(), static_cast<int>(cuts.size()), rel_tol, abs_tol, 96);
  return {q.value, q.error};
}

// Lambda for a line from the source in a layered medium. It depends on the
// line only through tf, rho_w (x's foot and distance) and mu = dot(w, axis),
// the rate of change of the layer coordinate along it (h(t) = h0 + mu t); hx
// = the layer coordinate of x.
LineValue line_integral_layered(const Geometry& g, double tf, double rho_w, double mu, double hx, double rel_tol,
                                double abs_tol) {
  if (!(rho_w > 0)) return {};  // measure zero (never hit by Gauss nodes)
  const Medium& m = *g.med;
  const DensityProfile& dp = m.density;
  const LayerColumn lc(dp);
  const double h0 = g.h0, t_foot = std::max(tf, 0.0);
  const double zeta_x = lc.column(h0, h0 + mu * t_foot, t_foot);
  const double t_far = m.sigma_t > 0 ? dp.invert_column(h0, mu, zeta_x + kTauCut / m.sigma_t) : kInf;
  const double g_hi = std::atan2(tf, rho_w);  // t = 0
  const double g_lo = std::isfinite(t_far) ? std::atan2(tf - t_far, rho_w) : -0.5 * kPi;
  if (!(g_hi > g_lo)) return {};
  std::vector<double> t_knots;
  if (std::abs(mu) > 1e-300)
    for (double hk : g.knots_h) {
      const double tk = (hk - h0) / mu;
      if (tk > 0 && tk < t_far) t_knots.push_back(tk);
    }
  // Columns in closed form through the layer coordinate (LayerColumn).
  auto f = [&](double gam) {
    const double c = std::cos(gam), t = tf - rho_w * std::sin(gam) / c;  // sin / cos: one sincos, no tan
    if (!(t >= 0) || !(c > 0)) return 0.0;
    const double hy = h0 + mu * t;
    const double rho = lc.rho(hy);
    if (rho == 0) return 0.0;
    const double S = m.sigma_s * rho * std::exp(-m.sigma_t * lc.column(h0, hy, t));
    if (S == 0) return 0.0;
    const double T = std::exp(-m.sigma_t * lc.column(hy, hx, rho_w / c));  // |x - y| = rho_w / cos(gamma)
    return S * g.phase->eval_theta(0.5 * kPi - gam) * T;
  };
  const double sig = m.sigma_t * dp.max_rho(h0, mu, t_foot);  // for the mean-free-path breakpoints
  return integrate_line(g, f, tf, rho_w, g_lo, g_hi, sig, t_knots, rel_tol, abs_tol);
}

// Lambda(w) for the line from the source along unit w, to the world point x (any medium).
LineValue line_integral(const Geometry& g, const Vec3& w, const Vec3& x, double rel_tol, double abs_tol) {
  const Vec3 rel = x - g.beam->position();
  const double tf = dot(rel, w);
  const Vec3& a = g.med->density.axis;
  return line_integral_layered(g, tf, length(rel - w * tf), dot(w, a), dot(x, a), rel_tol, abs_tol);
}

// The same Lambda in a homogeneous medium, where it depends on the line only
// through (tf, rho_w): S = sig_s exp(-sig_t t), T = exp(-sig_t rho_w / cos gamma).
double line_integral_homogeneous(const Geometry& g, double tf, double rho_w, double rel_tol) {
  if (!(rho_w > 0) || !(g.sig_s > 0)) return 0.0;
  const double t_far = g.sig_t > 0 ? std::max(tf, 0.0) + kTauCut / g.sig_t : kInf;
  const double g_hi = std::atan2(tf, rho_w);
  const double g_lo = std::isfinite(t_far) ? std::atan2(tf - t_far, rho_w) : -0.5 * kPi;
  if (!(g_hi > g_lo)) return 0.0;
  const PhaseFunction& p = *g.phase;
  auto f = [&](double gam) {
    const double c = std::cos(gam), t = tf - rho_w * std::sin(gam) / c;
    if (!(t >= 0) || !(c > 0)) return 0.0;
    return g.sig_s * std::exp(-g.sig_t * (t + rho_w / c)) * p.eval_theta(0.5 * kPi - gam);
  };
  static const std::vector<double> no_knots;
  return integrate_line(g, f, tf, rho_w, g_lo, g_hi, g.sig_t, no_knots, rel_tol, 0.0).value;
}

// L(theta_x, beta) = int_0^2pi dchi f_l(w): the beam lobe (1/sr) on the circle of
// directions w at angle beta from x^, x^ at angle theta_x from the beam axis.
// Angles by the haversine form (exact for tiny angles, B_l = 1e-8):
// sin^2(theta/2) = sin^2((theta_x - beta)/2) + sin(theta_x) sin(beta) sin^2(chi/2).
double lobe_ring(const GaussianLobe& lobe, double theta_x, double beta, double cap) {
  const double sa = std::sin(0.5 * (theta_x - beta)), s_a = sa * sa;
  const double pre = std::sin(theta_x) * std::sin(beta);
  const double sc = std::sin(0.5 * cap), s_cap = cap >= kPi ? 1.0 : sc * sc;
  if (s_a > s_cap) return 0.0;
  double chi_max = kPi;
  if (cap < kPi && pre > 0) {
    const double q = (s_cap - s_a) / pre;
    if (q < 1) chi_max = 2 * std::asin(std::sqrt(q));
  }
  auto f = [&](double chi) {
    const double sh = std::sin(0.5 * chi);
    return lobe.eval_theta(2 * std::asin(std::sqrt(std::min(1.0, s_a + pre * sh * sh))));
  };
  const double cuts[2] = {0.0, chi_max};
  return 2 * integrate_gk(f, cuts, 2, kLobeTol, 0.0, 32).value;  // even in chi
}

// r * phi1 at (z, r) in the beam frame, homogeneous medium. Lambda depends on
// the direction w only through its angle beta from x^, so the chi integral acts
// on the lobe alone: r phi1 = (r / D) int dbeta Lambda(D cos beta, D sin beta) L(theta_x, beta),
// one line integral per beta node instead of one per (beta, chi) node.
double r_phi1_homogeneous(const Geometry& g, double z, double r) {
  const BeamLight& b = *g.beam;
  if (b.is_delta()) return line_integral_homogeneous(g, z, r, kGammaTol);
  const double D = std::hypot(z, r);
  if (!(D > 0) || !(g.sig_s > 0)) return 0.0;
  const double theta_x = std::atan2(r, z);
  const double cap = std::min(kPi, b.cone_angle(kLobeCut));
  const double b_lo = std::max(0.0, theta_x - cap), b_hi = std::min(kPi, theta_x + cap);
  // Breakpoints: the lobe's ring peaks near beta = theta_x (width sigma_l per
  // axis); Lambda varies on the phase function's scale wp near beta = 0.
  std::vector<double> cuts = {b_lo, b_hi};
  if (theta_x > b_lo && theta_x < b_hi) cuts.push_back(theta_x);
  if (g.wp > b_lo && g.wp < b_hi && g.wp < 0.25 * (b_hi - b_lo)) cuts.push_back(g.wp);  // a peak narrow against the range
  std::sort(cuts.begin(), cuts.end());
  const GaussianLobe& lobe = *b.lobe();
  auto f = [&](double beta) {
    const double L = lobe_ring(lobe, theta_x, beta, cap);
    if (!(L > 0)) return 0.0;
    return L * line_integral_homogeneous(g, D * std::cos(beta), D * std::sin(beta), kLineTolH);
  };
  return integrate_gk(f, cuts.data(), static_cast<int>(cuts.size()), kBetaTol, 0.0, 96).value * r / D;
}

// Chebyshev-Lobatto interpolation on [-1, 1] of degree n through f[j] at
// s_j = cos(j pi / n) (barycentric form); the nodes of degree n are the even
// nodes of degree 2n, so doubling reuses every line integral.
double cheb_eval(const std::vector<double>& f, int n, int stride, double s) {
  double num = 0, den = 0;
  for (int j = 0; j <= n; ++j) {
    const double xj = std::cos(kPi * j / n);
    const double d = s - xj;
    if (d == 0) return f[static_cast<size_t>(j * stride)];
    const double wj = ((j % 2) ? -1.0 : 1.0) * ((j == 0 || j == n) ? 0.5 : 1.0) / d;
    num += wj * f[static_cast<size_t>(j * stride)];
    den += wj;
  }
  return num / den;
}

// The directions about x^ that r_phi1 integrates over: the beta range
// [b_lo, b_hi] about the lobe, the chi panels, and the frame (xh, e1, e2) in
// which e1 points toward the beam axis (the lobe sits at chi = 0).
struct DirectionFrame {
  Vec3 xh, e1, e2;
  double D = 0, theta_x = 0;
  std::vector<double> beta_cuts, chi_cuts;
  double chi_w = 1;  // 2 where the integrand is even in chi (axisymmetric media)
};

DirectionFrame direction_frame(const Geometry& g, const Vec3& rel, double D) {
  const BeamLight& b = *g.beam;
  DirectionFrame f;
  f.D = D;
  f.xh = rel / D;
  const Vec3 ax = b.direction();
  f.theta_x = angle_between(f.xh, ax);
  const double theta_x = f.theta_x;
  const double cap = std::min(kPi, b.cone_angle(kLobeCut));
  const double b_lo = std::max(0.0, theta_x - cap), b_hi = std::min(kPi, theta_x + cap);
  const bool pole_outside = theta_x > cap && theta_x + cap < kPi;
  const double chi_max = pole_outside ? std::asin(std::min(1.0, std::sin(cap) / std::sin(theta_x))) : kPi;
  // chi panels: one over the lobe's extent when x^ is outside the cap; else
  // panels graded toward chi = 0, where the lobe sits.
  if (pole_outside) f.chi_cuts = {0.0, chi_max};
  else f.chi_cuts = {0.0, kPi / 8, kPi};
  if (!g.axisymmetric) {
    std::vector<double> both;
    for (auto it = f.chi_cuts.rbegin(); it != f.chi_cuts.rend(); ++it) both.push_back(-*it);
    for (size_t k = 1; k < f.chi_cuts.size(); ++k) both.push_back(f.chi_cuts[k]);
    f.chi_cuts = both;
  }
  f.chi_w = g.axisymmetric ? 2.0 : 1.0;  // the integrand is even in chi when symmetric
  Vec3 e1 = ax - f.xh * std::cos(theta_x);
  if (length(e1) < 1e-300) e1 = Frame(f.xh).u;
  f.e1 = normalize(e1);
  f.e2 = cross(f.xh, f.e1);
  f.beta_cuts = {b_lo, b_hi};
  if (theta_x > b_lo && theta_x < b_hi) f.beta_cuts = {b_lo, theta_x, b_hi};
  return f;
}

// One beta node of r_phi1: its chi nodes' mu and weight (quadrature weight *
// lobe), and Lambda at the Chebyshev-Lobatto nodes of the current degree.
struct BetaNode {
  double tf, rho_w, mu_lo, mu_hi;
  std::vector<double> mu, weight;
  std::vector<double> lam;  // Lambda at the Lobatto nodes of the current degree (stride 1)
  int n = 0;
  double value = 0, delta = 0;  // lobe-weighted chi sum at degree n; |change| from degree n/2
};

// The beta nodes (Gauss-Legendre per beta panel) whose chi nodes see the lobe.
std::vector<BetaNode> beta_nodes(const Geometry& g, const DirectionFrame& f) {
  const BeamLight& b = *g.beam;
  const Vec3 ax = b.direction();
  const Vec3& a = g.med->density.axis;
  const double a_x = dot(f.xh, a), a_1 = dot(f.e1, a), a_2 = dot(f.e2, a);
  const double *bx, *bw, *cx, *cw;
  gauss_legendre(kNbeta, &bx, &bw);
  gauss_legendre(kNchi, &cx, &cw);
  std::vector<BetaNode> nodes;
  for (size_t p = 0; p + 1 < f.beta_cuts.size(); ++p) {
    const double pa = f.beta_cuts[p], pb = f.beta_cuts[p + 1];
    for (int kb = 0; kb < kNbeta; ++kb) {
      const double beta = 0.5 * (pa + pb) + 0.5 * (pb - pa) * bx[kb];
      const double wb = 0.5 * (pb - pa) * bw[kb];
      const double cb = std::cos(beta), sb = std::sin(beta);
      BetaNode nd;
      nd.tf = f.D * cb;
      nd.rho_w = f.D * sb;
      for (size_t q = 0; q + 1 < f.chi_cuts.size(); ++q) {
        const double ca = f.chi_cuts[q], cbnd = f.chi_cuts[q + 1];
        for (int kc = 0; kc < kNchi; ++kc) {
          const double chi = 0.5 * (ca + cbnd) + 0.5 * (cbnd - ca) * cx[kc];
          const double wc = 0.5 * (cbnd - ca) * cw[kc];
          const Vec3 w = normalize(f.xh * cb + (f.e1 * std::cos(chi) + f.e2 * std::sin(chi)) * sb);
          const double fl = b.lobe()->eval_theta(angle_between(w, ax));
          if (!(fl > 0)) continue;
          nd.mu.push_back(std::clamp(a_x * cb + sb * (a_1 * std::cos(chi) + a_2 * std::sin(chi)), -1.0, 1.0));
          nd.weight.push_back(wb * wc * fl);
        }
      }
      if (nd.mu.empty()) continue;
      nd.mu_lo = *std::min_element(nd.mu.begin(), nd.mu.end());
      nd.mu_hi = *std::max_element(nd.mu.begin(), nd.mu.end());
      nodes.push_back(std::move(nd));
    }
  }
  return nodes;
}

// The chi sums of the beta nodes with Lambda interpolated in mu: degree 2 then
// 4 for every node (a constant if mu hardly varies), then each node doubled
// until its change is below its share of kChebTol of the total. Sum of the
// nodes' values; 0 where the first estimate is not positive.
double chebyshev_chi_sums(const Geometry& g, std::vector<BetaNode>& nodes, double hx) {
  auto lambda = [&](const BetaNode& nd, double mu) {
    return line_integral_layered(g, nd.tf, nd.rho_w, mu, hx, kGammaTol, 0.0).value;
  };
  auto mu_of = [](const BetaNode& nd, int j, int n) {
    return 0.5 * (nd.mu_lo + nd.mu_hi) + 0.5 * (nd.mu_hi - nd.mu_lo) * std::cos(kPi * j / n);
  };
  auto chi_sum = [](const BetaNode& nd, int n, int stride, const std::vector<double>& lam) {
    double v = 0;
    const double half = 0.5 * (nd.mu_hi - nd.mu_lo), mid = 0.5 * (nd.mu_hi + nd.mu_lo);
    for (size_t k = 0; k < nd.mu.size(); ++k)
      v += nd.weight[k] * (half > 0 ? cheb_eval(lam, n, stride, std::clamp((nd.mu[k] - mid) / half, -1.0, 1.0))
                                    : lam[0]);
    return v;
  };
  // Degree doubling: lam holds degree 2n values; degree n is every other one.
  auto refine = [&](BetaNode& nd) {
    const int n2 = 2 * nd.n;
    std::vector<double> lam(static_cast<size_t>(n2 + 1));
    for (int j = 0; j <= n2; ++j)
      lam[static_cast<size_t>(j)] = (j % 2 == 0) ? nd.lam[static_cast<size_t>(j / 2)] : lambda(nd, mu_of(nd, j, n2));
    const double v = chi_sum(nd, n2, 1, lam);
    nd.delta = std::abs(v - nd.value);
    nd.value = v;
    nd.lam = std::move(lam);
    nd.n = n2;
  };
  double est = 0;
  for (BetaNode& nd : nodes) {
    if (!(nd.mu_hi - nd.mu_lo > 1e-12)) {
      const double l = lambda(nd, 0.5 * (nd.mu_lo + nd.mu_hi));
      nd.lam = {l};
      nd.value = chi_sum(nd, 0, 1, nd.lam);
      nd.n = -1;  // done
    } else {
      nd.n = 2;
      nd.lam.resize(3);
      for (int j = 0; j <= 2; ++j) nd.lam[static_cast<size_t>(j)] = lambda(nd, mu_of(nd, j, 2));
      nd.value = chi_sum(nd, 2, 1, nd.lam);
      refine(nd);
    }
    est += nd.value;
  }
  if (!(est > 0)) return 0.0;
  const double share = kChebTol * est / static_cast<double>(nodes.size());
  double sum = 0;
  for (BetaNode& nd : nodes) {
    while (nd.n > 0 && nd.n < kChebMax && nd.delta > share) refine(nd);
    sum += nd.value;
  }
  return sum;
}

// r * phi1 at the world point x whose distance from the beam axis is r (any
// layered medium). Directions about x^ in (beta, chi) on fixed Gauss-Legendre
// nodes that resolve the lobe. For one beta, Lambda depends on chi only through
// mu = dot(w, axis) (line_integral_layered), a smooth function on the interval
// the chi nodes span: it is interpolated there at Chebyshev-Lobatto nodes of
// degree 2, 4, 8, 16, 32 until the lobe-weighted chi sums of two successive
// degrees agree (kChebTol of the point's total), instead of one line integral
// per (beta, chi) node.
double r_phi1(const Geometry& g, const Vec3& x, double r) {
  const BeamLight& b = *g.beam;
  if (b.is_delta()) return line_integral(g, b.direction(), x, kGammaTol, 1e-300).value;
  const Vec3 rel = x - b.position();
  const double D = length(rel);
  if (!(D > 0)) return 0.0;
  const DirectionFrame f = direction_frame(g, rel, D);
  std::vector<BetaNode> nodes = beta_nodes(g, f);
  const double sum = chebyshev_chi_sums(g, nodes, dot(x, g.med->density.axis));
  return f.chi_w * sum * r / D;
}

// The azimuths in [0, 2 pi) where the ring (z, r) about the beam axis crosses
// a layer boundary (h(phi) = h_c + R cos(phi - phi_a) = knot): phi1 has a kink
// there (and S, T of the lines a jump). Sorted, crossings of knot pairs a hair
// apart merged.
std::vector<double> layer_crossings(const Geometry& g, const BeamLight& b, double z, double r) {
  const Frame& F = b.frame();
  const Vec3 a = g.med->density.axis;
  const double h_c = dot(b.position() + F.w * z, a);
  const double A1 = r * dot(F.u, a), A2 = r * dot(F.v, a), R = std::hypot(A1, A2);
  std::vector<double> cross;
  if (R > 0)
    for (double hk : g.knots_h) {
      const double c = (hk - h_c) / R;
      if (!(std::abs(c) < 1)) continue;
      const double pa = std::atan2(A2, A1), d = std::acos(c);
      for (double ph : {pa + d, pa - d}) cross.push_back(ph - 2 * kPi * std::floor(ph / (2 * kPi)));
    }
  std::sort(cross.begin(), cross.end());
  size_t kept = 0;  // merge crossings of knot pairs a hair apart
  for (size_t k = 0; k < cross.size(); ++k)
    if (kept == 0 || cross[k] - cross[kept - 1] > 1e-9) cross[kept++] = cross[k];
  cross.resize(kept);
  if (cross.size() > 1 && cross.back() - cross.front() > 2 * kPi - 1e-9) cross.pop_back();
  return cross;
}

// r * phi1 averaged over the azimuth phi of x on the ring (z, r).
double ring_average(const Geometry& g, const BeamLight& b, double z, double r) {
  const Frame& F = b.frame();
  auto at = [&](double ph) {
    return r_phi1(g, b.position() + F.to_world({r * std::cos(ph), r * std::sin(ph), z}), r);
  };
  if (g.homogeneous) return r_phi1_homogeneous(g, z, r);
  if (g.axisymmetric) return at(0.0);
  // Gauss-Legendre on each arc between layer crossings.
  const std::vector<double> cross = layer_crossings(g, b, z, r);
  if (!cross.empty()) {
    const double *px, *pw;
    gauss_legendre(kNphiArc, &px, &pw);
    double acc = 0;
    for (size_t k = 0; k < cross.size(); ++k) {
      const double pa = cross[k], pb = k + 1 < cross.size() ? cross[k + 1] : cross[0] + 2 * kPi;
      for (int q = 0; q < kNphiArc; ++q) acc += 0.5 * (pb - pa) * pw[q] * at(0.5 * (pa + pb) + 0.5 * (pb - pa) * px[q]);
    }
    return acc / (2 * kPi);
  }
  // Else the trapezoid rule in phi (periodic: fast convergence) on the
  // nested node sets of 2, 4 and kNphi = 8 points; 4 suffice where they
  // agree with 2 to kPhiTol (near the axis, where the ring is small
  // against the layers' variation).
  const double s2 = at(0.0) + at(kPi);
  const double s4 = s2 + at(0.5 * kPi) + at(1.5 * kPi);
  if (std::abs(s4 / 4 - s2 / 2) <= kPhiTol * std::abs(s4 / 4)) return s4 / 4;
  double s8 = s4;
  for (int k = 1; k < kNphi; k += 2) s8 += at(2 * kPi * k / kNphi);
  return s8 / kNphi;
}

// int dz int r phi1 dr over bin (i, j) of the grid: z panels zc, r from j dr
// to (j + 1) dr, wp the angular width of the light (phase or beam).
double bin_integral(const Geometry& g, const BeamLight& b, const std::vector<double>& zc, int i, int j, double dr,
                    double wp) {
  const double *zx, *zw, *rx, *rw;
  gauss_legendre(kNz, &zx, &zw);
  gauss_legendre(kNr, &rx, &rw);
  const double r0 = j * dr, r1 = (j + 1) * dr;
  double sum = 0;
  for (size_t pz = 0; pz + 1 < zc.size(); ++pz) {
    const double za = zc[pz], zb = zc[pz + 1];
    // Small panels (a quarter of the local scale or less: 1/sigma_t and the
    // distance from the source in z, z * wp in r) take 3 Gauss nodes
    // instead of 4: the rule's error there is O((h/L)^6), far below the
    // line tolerances. Only in homogeneous media, whose scales are known.
    const bool z_small = g.homogeneous && i > 0 && (zb - za) * g.sig_t < 0.25 && zb - za < 0.25 * za;
    const int nzq = z_small ? 3 : kNz;
    const double *qzx = zx, *qzw = zw;
    if (z_small) gauss_legendre(3, &qzx, &qzw);
    for (int q = 0; q < nzq; ++q) {
      const double z = 0.5 * (za + zb) + 0.5 * (zb - za) * qzx[q];
      const double wz = 0.5 * (zb - za) * qzw[q];
      // r panels: on the axis bin, geometric toward r = 0 down to the
      // scale z * width where the scattered light concentrates.
      std::vector<double> rc = {r0, r1};
      if (j == 0) {
        const int K = std::clamp(static_cast<int>(std::ceil(std::log2(dr / (z * wp)))) + 2, 2, 48);
        rc = {0.0};
        for (int k = K; k >= 0; --k) rc.push_back(dr * std::ldexp(1.0, -k));
      }
      double inner = 0;
      for (size_t pr = 0; pr + 1 < rc.size(); ++pr) {
        const double ra = rc[pr], rb = rc[pr + 1];
        const bool r_small = g.homogeneous && rb - ra < 0.25 * za * wp;
        const int nrq = r_small ? 3 : kNr;
        const double *qrx = rx, *qrw = rw;
        if (r_small) gauss_legendre(3, &qrx, &qrw);
        for (int k = 0; k < nrq; ++k)
          inner += 0.5 * (rb - ra) * qrw[k] * ring_average(g, b, z, 0.5 * (ra + rb) + 0.5 * (rb - ra) * qrx[k]);
      }
      sum += wz * inner;
    }
  }
  return sum;
}

class SingleModel final : public PsiModel {
 public:
  SingleModel()
      : PsiModel("single", "2",
                 "homogeneous media: beta integral (lobe ring x line integral) adaptive Gauss-Kronrod, tolerances 1e-4 "
                 "(beta, lines) and 1e-5 (lobe ring) on QUADPACK error estimates, measured within 1e-9 of a 20x24-node "
                 "1e-10 reference; other media: beam directions 2x8 x 10..40 Gauss-Legendre about x, Lambda "
                 "interpolated in mu = w . axis (Chebyshev degree 2..32, 1e-5 of each point's total), line integrals "
                 "adaptive Gauss-Kronrod split at density knots to 1e-7, azimuths of x 4 or 8 (trapezoid) or 4 Gauss "
                 "nodes per arc between layer-boundary crossings; lobe cut at exp(-25); bin average 4x4 Gauss-Legendre "
                 "in (z, r) (3 nodes on panels under a quarter of the local scale in homogeneous media), geometric panels "
                 "toward the source (first z bin) and toward the axis (first r bin); lines cut 40 optical depths beyond x") {}
  void evaluate_row(const PsiContext& ctx, int i, double* row) const override {
    const Scene& s = *ctx.scene;
    const PsiGrid& pg = s.psi;
    const BeamLight& b = s.beams[pg.beam];
    const Geometry g = make_geometry(s, b);
    const double dz = pg.dz(), dr = pg.dr(), z0 = i * dz;
    // z panels: geometric toward the source in the first bin (phi1 ~ 1/|x| there).
    std::vector<double> zc = {z0, z0 + dz};
    if (i == 0) {
      zc = {0.0};
      for (int k = kGradedZ; k >= 0; --k) zc.push_back(dz * std::ldexp(1.0, -k));
    }
    const double wp = std::min(phase_width(*s.phase), b.is_delta() ? kInf : 2 * std::sqrt(b.B_l()));
    // Bins of the row in parallel too (each a pure function of the scene, so
    // thread-count independent): the first row's bins cost far more than the
    // rest, and small grids have few rows.
    parallel_for(static_cast<size_t>(pg.nr), [&](size_t jj) {
      const int j = static_cast<int>(jj);
      const double r0 = j * dr, r1 = (j + 1) * dr;
      // V = pi (r1^2 - r0^2) dz; the azimuth contributes 2 pi.
      row[j] = 2.0 * bin_integral(g, b, zc, i, j, dr, wp) / ((r1 - r0) * (r1 + r0) * dz);
    });
  }
};

}  // namespace

std::unique_ptr<PsiModel> make_single_model() { return std::make_unique<SingleModel>(); }

}  // namespace bs::nb
