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
// Bin average: (1/V) int r phi1 dr dz (dphi), Gauss-Legendre in z and r,
// adaptive in r on the axis bin (light concentrated within z sqrt(B) of the axis).
#include <algorithm>
#include <cmath>
#include <vector>

#include "core/quadrature.h"
#include "psi_model.h"

namespace bs::nb {
namespace {

constexpr double kGammaTol = 1e-7;   // relative tolerance of each point's line integrals (see r_phi1)
constexpr int kNz = 4, kNr = 4;      // Gauss-Legendre nodes per bin panel (z, r)
constexpr int kGradedZ = 4;          // geometric panels toward the source in the first z bin
constexpr int kNbeta = 8;            // Gauss-Legendre nodes per beta panel (2 panels)
constexpr int kNchi = 10;            // Gauss-Legendre nodes per chi panel
constexpr int kNphi = 8;             // azimuths of x (only for media not symmetric about the beam)
constexpr double kTauCut = 40;       // lines are cut this optical depth beyond x (e^-40 relative)
constexpr double kLobeCut = 25;      // lobe exp(-theta^2/(4 B_l)) below e^-25 is dropped

// Angular width of the forward peak, rad: sqrt(<theta^2>) = 2 sqrt(B) for the
// Gaussian, ~ 1 - g for a peaked HG (whose equivalent_B overstates the peak width).
double phase_width(const PhaseFunction& p) {
  return std::max(1e-12, std::min(2 * std::sqrt(p.equivalent_B()), 1 - p.mean_cosine()));
}

struct Geometry {
  const Scene* scene;
  const BeamLight* beam;
  const Medium* med;
  const PhaseFunction* phase;
  bool axisymmetric;
};

// Lambda(w) for the line from the source along unit w, to the world point x.
struct LineValue { double value = 0, error = 0; };

LineValue line_integral(const Geometry& g, const Vec3& w, const Vec3& x, double rel_tol, double abs_tol,
                        int max_panels = 400) {
  const Vec3 src = g.beam->position();
  const Vec3 rel = x - src;
  const double tf = dot(rel, w);
  const double rho_w = length(rel - w * tf);
  if (!(rho_w > 0)) return {};  // measure zero (never hit by Gauss nodes)
  const Medium& m = *g.med;
  const Ray line{src, w};
  const double tau_x = m.optical_depth(line, 0, std::max(tf, 0.0));
  const double t_far = m.distance_for_optical_depth(line, tau_x + kTauCut);
  const double g_hi = std::atan2(tf, rho_w);  // t = 0
  const double g_lo = std::isfinite(t_far) ? std::atan2(tf - t_far, rho_w) : -0.5 * kPi;
  if (!(g_hi > g_lo)) return {};
  auto f = [&](double gam) {
    const double t = tf - rho_w * std::tan(gam);
    if (!(t >= 0)) return 0.0;
    const Vec3 y = src + w * t;
    const double rho = m.rho(y);
    if (rho == 0) return 0.0;
    const double S = m.sigma_s * rho * std::exp(-m.optical_depth(line, 0, t));
    if (S == 0) return 0.0;
    const Vec3 d = x - y;
    const double len = length(d);
    const double T = std::exp(-m.optical_depth(Ray{y, d / len}, 0, len));
    return S * g.phase->eval_theta(0.5 * kPi - gam) * T;
  };
  // Split where the scattering angle (pi/2 - gamma) leaves the phase function's
  // forward peak (width wp), so the adaptive rule sees the peak from the first panel.
  const double wp = phase_width(*g.phase);
  const double cut = std::clamp(g_hi - 6 * wp, g_lo, g_hi);
  LineValue v;
  for (const auto& [a, b] : {std::pair{g_lo, cut}, std::pair{cut, g_hi}}) {
    if (!(b > a)) continue;
    const auto q = integrate(f, a, b, rel_tol, 0.5 * abs_tol, max_panels);
    v.value += q.value;
    v.error += q.error;
  }
  return v;
}

// r * phi1 at the world point x whose distance from the beam axis is r.
double r_phi1(const Geometry& g, const Vec3& x, double r) {
  const BeamLight& b = *g.beam;
  if (b.is_delta()) return line_integral(g, b.direction(), x, kGammaTol, 1e-300).value;
  const Vec3 rel = x - b.position();
  const double D = length(rel);
  if (!(D > 0)) return 0.0;
  const Vec3 xh = rel / D, ax = b.direction();
  const double theta_x = angle_between(xh, ax);
  const double cap = std::min(kPi, std::sqrt(4 * b.B_l() * kLobeCut));
  const double b_lo = std::max(0.0, theta_x - cap), b_hi = std::min(kPi, theta_x + cap);
  const bool pole_outside = theta_x > cap && theta_x + cap < kPi;
  const double chi_max = pole_outside ? std::asin(std::min(1.0, std::sin(cap) / std::sin(theta_x))) : kPi;
  // chi panels: one over the lobe's extent when x^ is outside the cap; else
  // panels graded toward chi = 0, where the lobe sits.
  std::vector<double> chi_cuts;
  if (pole_outside) chi_cuts = {0.0, chi_max};
  else chi_cuts = {0.0, kPi / 8, kPi};
  if (!g.axisymmetric) {
    std::vector<double> both;
    for (auto it = chi_cuts.rbegin(); it != chi_cuts.rend(); ++it) both.push_back(-*it);
    for (size_t k = 1; k < chi_cuts.size(); ++k) both.push_back(chi_cuts[k]);
    chi_cuts = both;
  }
  const double chi_w = g.axisymmetric ? 2.0 : 1.0;  // the integrand is even in chi when symmetric
  // Frame about x^: e1 points toward the beam axis (the lobe sits at chi = 0).
  Vec3 e1 = ax - xh * std::cos(theta_x);
  if (length(e1) < 1e-300) e1 = Frame(xh).u;
  e1 = normalize(e1);
  const Vec3 e2 = cross(xh, e1);
  const double *bx, *bw, *cx, *cw;
  gauss_legendre(kNbeta, &bx, &bw);
  gauss_legendre(kNchi, &cx, &cw);
  std::vector<double> beta_cuts = {b_lo, b_hi};
  if (theta_x > b_lo && theta_x < b_hi) beta_cuts = {b_lo, theta_x, b_hi};
  struct Node { Vec3 w; double weight; };  // weight = quadrature weight * lobe
  std::vector<Node> nodes;
  for (size_t p = 0; p + 1 < beta_cuts.size(); ++p) {
    const double pa = beta_cuts[p], pb = beta_cuts[p + 1];
    for (int kb = 0; kb < kNbeta; ++kb) {
      const double beta = 0.5 * (pa + pb) + 0.5 * (pb - pa) * bx[kb];
      const double wb = 0.5 * (pb - pa) * bw[kb];
      const double cb = std::cos(beta), sb = std::sin(beta);
      for (size_t q = 0; q + 1 < chi_cuts.size(); ++q) {
        const double ca = chi_cuts[q], cbnd = chi_cuts[q + 1];
        for (int kc = 0; kc < kNchi; ++kc) {
          const double chi = 0.5 * (ca + cbnd) + 0.5 * (cbnd - ca) * cx[kc];
          const double wc = 0.5 * (cbnd - ca) * cw[kc];
          const Vec3 w = normalize(xh * cb + (e1 * std::cos(chi) + e2 * std::sin(chi)) * sb);
          const double fl = b.lobe()->eval_theta(angle_between(w, ax));
          if (fl > 0) nodes.push_back({w, wb * wc * fl});
        }
      }
    }
  }
  // Two passes: every line by one 15-point Kronrod rule per panel (value and
  // the |G7 - K15| error estimate), then only the lines whose error exceeds their share of
  // kGammaTol * total are redone, so negligible lines are not resolved to 1e-7 of themselves.
  std::vector<LineValue> lv(nodes.size());
  double est = 0;
  for (size_t k = 0; k < nodes.size(); ++k) {
    lv[k] = line_integral(g, nodes[k].w, x, 1e-3, 1e-300, 1);  // one Kronrod panel each: value + error
    est += nodes[k].weight * lv[k].value;
  }
  if (!(est > 0)) return 0.0;
  double sum = 0;
  const double per_line = kGammaTol * est / static_cast<double>(nodes.size());
  for (size_t k = 0; k < nodes.size(); ++k) {
    if (nodes[k].weight * lv[k].error > per_line)
      lv[k] = line_integral(g, nodes[k].w, x, kGammaTol, per_line / nodes[k].weight);
    sum += nodes[k].weight * lv[k].value;
  }
  return chi_w * sum * r / D;
}

class SingleModel final : public PsiModel {
 public:
  std::string name() const override { return "single"; }
  std::string version() const override { return "1"; }
  std::string accuracy() const override {
    return "line integrals adaptive Gauss-Kronrod, 1e-7 of each point's fluence; beam directions 2x8 x 10..20 "
           "Gauss-Legendre about x (lobe cut at exp(-25)); bin average 4x4 Gauss-Legendre in (z, r), geometric "
           "panels toward the source (first z bin) and toward the axis (first r bin); lines cut 40 optical depths "
           "beyond x";
  }
  void evaluate_row(const PsiContext& ctx, int i, double* row) const override {
    const Scene& s = *ctx.scene;
    const PsiGrid& pg = s.psi;
    const BeamLight& b = s.beams[pg.beam];
    Geometry g{&s, &b, &s.medium, s.phase.get(), false};
    const DensityProfile& dp = s.medium.density;
    g.axisymmetric = dp.homogeneous() || std::abs(std::abs(dot(dp.axis, b.direction())) - 1.0) < 1e-12;
    const Frame& F = b.frame();
    const int nphi = g.axisymmetric ? 1 : kNphi;
    const double *zx, *zw, *rx, *rw;
    gauss_legendre(kNz, &zx, &zw);
    gauss_legendre(kNr, &rx, &rw);
    const double dz = pg.dz(), dr = pg.dr(), z0 = i * dz;
    // Average over azimuth phi of x and the z nodes of r * phi1 as a function of r.
    auto ring = [&](double z, double r) {
      double acc = 0;
      for (int k = 0; k < nphi; ++k) {
        const double ph = 2 * kPi * (k + 0.5) / nphi;
        const Vec3 x = b.position() + F.to_world({r * std::cos(ph), r * std::sin(ph), z});
        acc += r_phi1(g, x, r);
      }
      return acc / nphi;
    };
    // z panels: geometric toward the source in the first bin (phi1 ~ 1/|x| there).
    std::vector<double> zc = {z0, z0 + dz};
    if (i == 0) {
      zc = {0.0};
      for (int k = kGradedZ; k >= 0; --k) zc.push_back(dz * std::ldexp(1.0, -k));
    }
    const double wp = std::min(phase_width(*s.phase), b.is_delta() ? kInf : 2 * std::sqrt(b.B_l()));
    for (int j = 0; j < pg.nr; ++j) {
      const double r0 = j * dr, r1 = (j + 1) * dr;
      double sum = 0;  // int dz int r phi1 dr over the bin
      for (size_t pz = 0; pz + 1 < zc.size(); ++pz) {
        const double za = zc[pz], zb = zc[pz + 1];
        for (int q = 0; q < kNz; ++q) {
          const double z = 0.5 * (za + zb) + 0.5 * (zb - za) * zx[q];
          const double wz = 0.5 * (zb - za) * zw[q];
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
            for (int k = 0; k < kNr; ++k) inner += 0.5 * (rb - ra) * rw[k] * ring(z, 0.5 * (ra + rb) + 0.5 * (rb - ra) * rx[k]);
          }
          sum += wz * inner;
        }
      }
      // V = pi (r1^2 - r0^2) dz; the azimuth contributes 2 pi.
      row[j] = 2.0 * sum / ((r1 - r0) * (r1 + r0) * dz);
    }
  }
};

}  // namespace

std::unique_ptr<PsiModel> make_single_model() { return std::make_unique<SingleModel>(); }

}  // namespace bs::nb
