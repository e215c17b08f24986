// Optical depth in closed form (core/physics/density.h, core/physics/medium.h) against
// high-accuracy quadrature of an independently written rho(h), for every
// profile with and without a slab, along oblique, grazing (mu ~ 1e-12),
// layer-parallel (mu = 0) and axis-parallel rays in both directions; the
// inversion; and free-flight samples against their distribution.
#include <catch2/catch.hpp>
#include <fmt/format.h>

#include <functional>

#include "core/physics/medium.h"
#include "core/util/quadrature.h"
#include "core/util/rng.h"
#include "lobe_checks.h"
#include "support/stats.h"

using namespace bs;

namespace {

const Vec3 kAxis = normalize(Vec3(1, 2, 2));
const Vec3 kPerp = normalize(cross(kAxis, Vec3(1, 0, 0)));
const Vec3 kPerp2 = cross(kAxis, kPerp);

struct Profile {
  std::string name;
  DensityProfile d;
  std::function<double(double)> rho;  // reference rho(h), written here
  std::vector<double> breaks;         // h where rho has a kink or a jump
  double tail_lo = 0, tail_hi = 0;    // does rho stay > 0 as h -> -inf / +inf (1) or not (0)
};

double table_ref(const std::vector<double>& h, const std::vector<double>& r, double x) {
  if (x <= h.front()) return r.front();
  if (x >= h.back()) return r.back();
  for (size_t k = 0; k + 1 < h.size(); ++k)
    if (x >= h[k] && x <= h[k + 1]) return r[k] + (r[k + 1] - r[k]) * (x - h[k]) / (h[k + 1] - h[k]);
  return 0;
}

std::vector<Profile> profiles() {
  std::vector<Profile> out;
  auto add = [&](Profile p, bool slab) {
    if (slab) {
      p.name += "+slab";
      p.d.h_min = -0.5;
      p.d.h_max = 1.7;
      auto inner = p.rho;
      p.rho = [inner](double h) { return (h < -0.5 || h > 1.7) ? 0.0 : inner(h); };
      p.breaks.insert(p.breaks.end(), {-0.5, 1.7});
      p.tail_lo = p.tail_hi = 0;
    }
    out.push_back(p);
  };
  for (bool slab : {false, true}) {
    Profile c{"constant", {}, [](double) { return 0.7; }, {}, 1, 1};
    c.d.kind = DensityProfile::Kind::Constant;
    c.d.rho0 = 0.7;
    c.d.axis = kAxis;
    add(c, slab);
    // Zero-density layer [-1, 0], a 1e6 jump over 1e-6 at h = 0.5, zero beyond 3.
    const std::vector<double> th = {-2, -1, 0, 0.5, 0.5 + 1e-6, 1.5, 3}, tr = {0.5, 0, 0, 1e-3, 1e3, 1e3, 0};
    Profile t{"table", {}, [th, tr](double h) { return table_ref(th, tr, h); }, th, 1, 0};
    t.d.kind = DensityProfile::Kind::Table;
    t.d.knot_h = th;
    t.d.knot_rho = tr;
    t.d.axis = kAxis;
    add(t, slab);
    Profile e{"exponential", {}, [](double h) { return 2.0 * std::exp(-(h - 0.5) / 0.3); }, {}, 1, 0};
    e.d.kind = DensityProfile::Kind::Exponential;
    e.d.rho0 = 2.0;
    e.d.h_ref = 0.5;
    e.d.scale_height = 0.3;
    e.d.axis = kAxis;
    add(e, slab);
  }
  return out;
}

Ray make_ray(double h0, double mu) {
  const Vec3 o = kAxis * h0 + kPerp * 0.37 - kPerp2 * 1.1;
  const Vec3 d = std::abs(mu) == 1 ? kAxis * mu : normalize(kAxis * mu + kPerp2 * std::sqrt(1 - mu * mu));
  return {o, d};
}

// int_t0^t1 rho(h(o + s d)) ds by adaptive quadrature, split where h crosses
// a break and into 64 equal pieces.
double ref_column(const Profile& p, const Ray& r, double t0, double t1) {
  const double h0 = dot(r.o, kAxis), mu = dot(r.d, kAxis);
  std::vector<double> cuts = {t0, t1};
  for (int k = 1; k < 64; ++k) cuts.push_back(t0 + (t1 - t0) * k / 64.0);
  if (mu != 0)
    for (double hb : p.breaks) {
      const double s = (hb - h0) / mu;
      if (s > t0 && s < t1) cuts.push_back(s);
    }
  std::sort(cuts.begin(), cuts.end());
  // h = h0 + mu s is the layer coordinate's exact path; evaluating
  // dot(o + s d, axis) instead loses ~1e-16 |s| to rounding, which at
  // s ~ 1e12 (grazing rays) moves a layer boundary by ~1e7 in s.
  auto f = [&](double s) { return p.rho(h0 + mu * s); };
  double sum = 0;
  for (size_t i = 0; i + 1 < cuts.size(); ++i)
    if (cuts[i + 1] > cuts[i]) sum += integrate(f, cuts[i], cuts[i + 1], 1e-13, 1e-300, 2000).value;
  return sum;
}

// Column along the whole ray, +inf when density never ends in the direction of travel.
double ref_total(const Profile& p, const Ray& r) {
  const double h0 = dot(r.o, kAxis), mu = dot(r.d, kAxis);
  if (mu == 0) return p.rho(h0) > 0 ? kInf : 0.0;
  if ((mu > 0 && p.tail_hi) || (mu < 0 && p.tail_lo)) return kInf;
  double h_far;
  if (p.d.bounded()) h_far = mu > 0 ? p.d.h_max : p.d.h_min;
  else if (p.d.kind == DensityProfile::Kind::Table) h_far = mu > 0 ? p.d.knot_h.back() : p.d.knot_h.front();
  else h_far = std::max(h0, p.d.h_ref) + 80 * p.d.scale_height;  // rest below e^-80 relative
  const double s = (h_far - h0) / mu;
  return s > 0 ? ref_column(p, r, 0, s) : 0.0;
}

const std::vector<double> kH0 = {-2.5, -0.7, -1.0, 0.2, 0.5000005, 1.0, 2.5};
const std::vector<double> kMu = {1, -1, 0.6, -0.6, 0.05, -0.05, 1e-12, -1e-12, 0};

// f(profile, medium of sigma_t 1.3 with its density, ray, h0, mu) for every
// profile and every ray of kH0 x kMu.
template <class F>
void for_each_ray(F f) {
  for (const auto& p : profiles()) {
    Medium m;
    m.sigma_t = 1.3;
    m.density = p.d;
    for (double h0 : kH0)
      for (double mu : kMu) f(p, m, make_ray(h0, mu), h0, mu);
  }
}

}  // namespace

TEST_CASE("rho_at_h matches the reference density", "[medium]") {
  for (const auto& p : profiles()) {
    INFO(p.name);
    for (double h = -3.0; h <= 3.5; h += 0.0137) CHECK(p.d.rho_at_h(h) == Approx(p.rho(h)).epsilon(1e-12).margin(1e-300));
    for (double h : p.breaks) CHECK(p.d.rho_at_h(h) == Approx(p.rho(h)).epsilon(1e-9));
  }
}

TEST_CASE("optical depth in closed form equals quadrature for every profile and ray", "[medium]") {
  int checked = 0;
  for (const auto& p : profiles()) {
    Medium m;
    m.sigma_t = 1.3;
    m.sigma_s = 1.0;
    m.sigma_a = 0.3;
    m.density = p.d;
    for (double h0 : kH0)
      for (double mu : kMu)
        for (double dt : {0.3, 4.0, 40.0}) {
          const Ray r = make_ray(h0, mu);
          INFO(p.name << " h0 " << h0 << " mu " << mu << " dt " << dt);
          const double ref = ref_column(p, r, 0, dt);
          CHECK(m.column(r, 0, dt) == Approx(ref).epsilon(1e-9).margin(1e-13));
          CHECK(m.optical_depth(r, 0, dt) == Approx(1.3 * ref).epsilon(1e-9).margin(1e-13));
          CHECK(m.transmittance(r, 0, dt) == Approx(std::exp(-1.3 * ref)).epsilon(1e-8).margin(1e-300));
          // A sub-interval not starting at the origin.
          CHECK(m.column(r, 0.25 * dt, 0.75 * dt) ==
                Approx(ref_column(p, r, 0.25 * dt, 0.75 * dt)).epsilon(1e-9).margin(1e-13));
          CHECK(m.column(r, dt, 0.5 * dt) == 0.0);  // empty interval
          ++checked;
        }
  }
  CHECK(checked == 6 * 7 * 9 * 3);
}

TEST_CASE("optical depth to infinity: finite where the density ends, never NaN", "[medium]") {
  for_each_ray([](const Profile& p, const Medium& m, const Ray& r, double h0, double mu) {
    INFO(p.name << " h0 " << h0 << " mu " << mu);
    const double ref = ref_total(p, r);
    const double col = m.column(r, 0, kInf);
    CHECK_FALSE(std::isnan(col));
    if (std::isfinite(ref)) CHECK(col == Approx(ref).epsilon(1e-9).margin(1e-13));
    else CHECK(col == kInf);
    CHECK(m.transmittance(r, 0, kInf) == Approx(std::exp(-1.3 * ref)).epsilon(1e-8).margin(1e-300));
  });
}

TEST_CASE("distance_for_optical_depth inverts the optical depth", "[medium]") {
  for_each_ray([](const Profile& p, const Medium& m, const Ray& r, double h0, double mu) {
    const double total = 1.3 * ref_total(p, r);
    for (double tau : {1e-9, 0.1, 1.0, 5.0, 50.0}) {
      INFO(p.name << " h0 " << h0 << " mu " << mu << " tau " << tau << " total " << total);
      const double t = m.distance_for_optical_depth(r, tau);
      if (std::isfinite(t)) {
        CHECK(t >= 0);
        // t itself is only known to an ulp: at t ~ 1e12 (grazing) that is
        // ~1e-4 in length, so allow the optical depth of a few ulps.
        const double ha = dot(r.o, kAxis), hb = ha + dot(r.d, kAxis) * t;
        double rho_max = std::max(p.rho(ha), p.rho(hb));
        for (double hk : p.breaks)
          if ((hk - ha) * (hk - hb) <= 0 || std::abs(hk - hb) < 1e-9) rho_max = std::max(rho_max, p.rho(hk));
        const double margin = 1.3 * rho_max * 8 * std::numeric_limits<double>::epsilon() * std::max(t, 1.0);
        CHECK(1.3 * ref_column(p, r, 0, t) == Approx(tau).epsilon(1e-8).margin(margin));
        CHECK(tau <= total * (1 + 1e-9));
      } else {
        CHECK(total <= tau * (1 + 1e-9));
      }
    }
    CHECK(m.distance_for_optical_depth(r, 0.0) == 0.0);
  });
}

TEST_CASE("free-flight samples follow 1 - exp(-tau(t)) and escape with probability exp(-tau_total)", "[medium][stat]") {
  struct FF {
    int profile;  // index into profiles()
    double sigma_t, h0, mu;
  };
  // profiles(): 0 constant, 1 table, 2 exponential, 3-5 the same with the slab.
  const std::vector<FF> cases = {{0, 0.8, 0.2, 0.6},    {3, 0.8, -2.5, 0.6},  {3, 0.8, 2.5, -1.0},
                                 {1, 0.5, -2.5, 1.0},   {4, 0.5, 0.45, -0.6}, {2, 0.02, -0.7, 0.6},
                                 {5, 0.05, 1.0, -0.6},  {5, 0.3, 2.5, -1.0},  {3, 0.8, 0.2, 1e-12},
                                 {2, 0.8, 0.2, -1e-12}, {1, 0.8, -0.5, 0.0},  {4, 0.3, 0.3, -1e-12}};
  const auto ps = profiles();
  const size_t n = 100000;
  const double alpha = bs::test::sidak_alpha(1e-3, cases.size());
  std::vector<double> esc, esc_se, esc_e;
  for (size_t ci = 0; ci < cases.size(); ++ci) {
    const FF& c = cases[ci];
    const Profile& p = ps[c.profile];
    Medium m;
    m.sigma_t = c.sigma_t;
    m.density = p.d;
    const Ray r = make_ray(c.h0, c.mu);
    const double tau_tot = c.sigma_t * ref_total(p, r);
    const double p_esc = std::exp(-tau_tot);
    // Cells: 40 equal t bins up to where tau reaches min(10, tau_tot), then the tail and the escape.
    const double t_end = m.distance_for_optical_depth(r, std::min(10.0, tau_tot * (1 - 1e-6)));
    const int nb = 40;
    std::vector<double> edges;
    for (int k = 0; k <= nb; ++k) edges.push_back(std::isfinite(t_end) && t_end > 0 ? t_end * k / nb : 0.0);
    std::vector<double> cdf;  // P(t < edge)
    double tau_prev = 0;
    for (int k = 0; k <= nb; ++k) {
      if (k > 0) tau_prev += c.sigma_t * ref_column(p, r, edges[k - 1], edges[k]);
      cdf.push_back(-std::expm1(-tau_prev));
    }
    std::vector<double> expected, observed(nb + 2, 0.0);
    for (int k = 0; k < nb; ++k) expected.push_back(n * (cdf[k + 1] - cdf[k]));
    expected.push_back(n * std::max(0.0, (1 - cdf[nb]) - p_esc));
    expected.push_back(n * p_esc);
    double escapes = 0;
    for (size_t k = 0; k < n; ++k) {
      Sampler s(900 + ci, k);
      const double t = m.sample_free_flight(r, s.next());
      int cell;
      if (!std::isfinite(t)) {
        cell = nb + 1;
        escapes += 1;
      } else if (!(t < edges[nb])) {
        cell = nb;
      } else {
        cell = static_cast<int>(std::upper_bound(edges.begin(), edges.end(), t) - edges.begin()) - 1;
      }
      observed[static_cast<size_t>(cell)] += 1;
    }
    int dof = 0;
    const double pv = bs::test::chi2_pvalue(observed, expected, 5.0, &dof);
    INFO("case " << ci << " (" << p.name << " mu " << c.mu << "): chi2 p " << pv << " dof " << dof << " tau_tot "
                 << tau_tot);
    CHECK(pv > alpha);
    esc.push_back(escapes);
    esc_se.push_back(std::sqrt(n * p_esc * (1 - p_esc)));
    esc_e.push_back(n * p_esc);
  }
  const auto z = bs::test::z_test(esc, esc_se, esc_e, {}, 1e-3, 0.0);
  INFO(z.message);
  CHECK(z.pass);
}

TEST_CASE("a homogeneous medium's shortcut gives the general path's bits", "[medium]") {
  // Medium::column and distance_for_optical_depth skip the piecewise path
  // for a constant unbounded density; DensityProfile's own column and
  // invert_column are that general path.
  Sampler s(3, 1);
  for (double rho0 : {0.0, 1e-300, 0.37, 1.0, 2.5e7}) {
    Medium m;
    m.sigma_t = 1.7;
    m.density.rho0 = rho0;
    REQUIRE(m.homogeneous());
    for (int k = 0; k < 200; ++k) {
      const Vec3 o{8 * s.next() - 4, 8 * s.next() - 4, 8 * s.next() - 4};
      const double z = 2 * s.next() - 1, phi = 6.283185307179586 * s.next(), rr = std::sqrt(1 - z * z);
      const Ray r{o, {rr * std::cos(phi), rr * std::sin(phi), z}};
      const double mu = dot(r.d, m.density.axis), t0 = k % 3 ? 10 * s.next() : 0.0;
      const double t1 = k % 5 == 0 ? kInf : t0 + 20 * s.next() * s.next();
      INFO("rho0 " << rho0 << " t0 " << t0 << " t1 " << t1);
      CHECK(m.column(r, t0, t1) == m.density.column(dot(r.o, m.density.axis) + mu * t0, mu, t1 - t0));
      for (double tau : {0.0, 1e-12, 0.3, 7.0, 800.0}) {
        const double general = m.density.invert_column(dot(r.o, m.density.axis), mu, tau / m.sigma_t);
        CHECK(m.distance_for_optical_depth(r, tau) == general);
      }
    }
  }
}
