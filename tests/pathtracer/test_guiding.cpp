// The camera walk's guide (guide_field.h, guided_direction.h, vmf.h): its
// samplers against their own densities (pbrt-style chi-square over the
// sphere: histogram of samples against the pdf integrated over each bin),
// the densities' normalisation, the EM fit on a known mixture, and the
// training's independence of the thread count. The images it makes are
// tested in test_guiding_image.cpp.
#include <catch2/catch.hpp>

#include "pathtracer/guide_train.h"
#include "pathtracer/guided_direction.h"
#include "pathtracer/join_thinning.h"
#include "pt_test_util.h"
#include "support/stats.h"

using namespace bs;
using namespace bs::pt;

namespace {

// Bins over the sphere, pbrt-style: nt bands of theta (uniform in the angle,
// so that they are fine near the axis, where the lobes are) times nphi
// sectors, in the frame of `axis`.
constexpr int kNt = 40, kNphi = 32;
int bin_of(const Frame& f, const Vec3& w) {
  const Vec3 d = f.to_local(w);
  const double theta = std::acos(std::clamp(d.z, -1.0, 1.0));
  double phi = std::atan2(d.y, d.x);
  if (phi < 0) phi += 2 * kPi;
  const int it = std::clamp(static_cast<int>(theta / kPi * kNt), 0, kNt - 1);
  const int ip = std::clamp(static_cast<int>(phi / (2 * kPi) * kNphi), 0, kNphi - 1);
  return it * kNphi + ip;
}
// The integral of pdf over each bin (midpoint rule on sub x sub cells, sin(theta) dtheta dphi).
template <class P>
std::vector<double> integrate_bins(const Frame& f, P&& pdf, int sub = 10) {
  std::vector<double> e(kNt * kNphi, 0.0);
  const double dt = kPi / (kNt * sub), dphi = 2 * kPi / (kNphi * sub);
  for (int i = 0; i < kNt * sub; ++i) {
    const double theta = (i + 0.5) * dt, st = std::sin(theta), ct = std::cos(theta);
    for (int j = 0; j < kNphi * sub; ++j) {
      const double phi = (j + 0.5) * dphi;
      const Vec3 d = f.to_world({st * std::cos(phi), st * std::sin(phi), ct});
      e[(i / sub) * kNphi + j / sub] += pdf(d) * st * dt * dphi;
    }
  }
  return e;
}
// p-value of n draws of sample() against pdf binned about axis; also checks
// that pdf integrates to 1 over the sphere.
template <class S, class P>
double chi2_sphere(S&& sample, P&& pdf, int n, uint64_t seed, const Vec3& axis = {0, 0, 1}) {
  const Frame f(normalize(axis));
  std::vector<double> expd = integrate_bins(f, pdf), obs(expd.size(), 0.0);
  double total = 0;
  for (double e : expd) total += e;
  CHECK(total == Approx(1.0).epsilon(2e-3));
  Sampler s(seed, 1, 2);
  for (int i = 0; i < n; ++i) {
    const Vec3 d = sample(s);
    REQUIRE(std::abs(length(d) - 1) < 1e-9);
    obs[bin_of(f, d)] += 1;
  }
  for (double& e : expd) e *= n / total;
  return bs::test::chi2_pvalue(obs, expd);
}

VmfMixture three_lobes() {
  VmfMixture m;
  m.n = 3;
  m.lobe[0] = {normalize(Vec3{1, 0.2, 0.1}), 20};
  m.lobe[1] = {normalize(Vec3{-0.3, 1, 0.5}), 3};
  m.lobe[2] = {normalize(Vec3{0, -0.2, -1}), 60};
  m.weight[0] = 0.5, m.weight[1] = 0.3, m.weight[2] = 0.2;
  m.finish();
  return m;
}

}  // namespace

TEST_CASE("vMF lobe: samples follow the pdf, which integrates to 1", "[pathtracer][guiding]") {
  for (const double kappa : {0.0, 0.3, 4.0, 40.0, 400.0}) {
    const VmfLobe l{normalize(Vec3{0.3, -0.5, 0.8}), kappa};
    const double p = chi2_sphere([&](Sampler& s) { const double u = s.next(); return l.sample(u, s.next()); },
                                 [&](const Vec3& d) { return l.pdf(d); }, 100000, 3, l.mu);
    INFO("kappa " << kappa << " p = " << p);
    CHECK(p > 1e-4);
  }
  // The phase stand-in: mean cosine matched.
  for (const double g : {0.2, 0.6, 0.9, 0.99}) {
    const double k = vmf_kappa_for_mean_cosine(g);
    CHECK(1 / std::tanh(k) - 1 / k == Approx(g).epsilon(1e-6));
  }
}

TEST_CASE("guided direction: the mixture's samples follow its pdf, which integrates to 1", "[pathtracer][guiding]") {
  const VmfMixture mix = three_lobes();
  double total = 0;
  for (double e : integrate_bins(Frame(mix.lobe[0].mu), [&](const Vec3& d) { return mix.pdf(d); })) total += e;
  CHECK(total == Approx(1.0).epsilon(2e-3));
  const auto gauss = make_gaussian_phase(0.05), hg = make_henyey_greenstein_phase(0.6), iso = make_isotropic_phase();
  const Vec3 wos[] = {normalize(Vec3{0.2, 0.1, -1}), normalize(Vec3{-1, 0.3, 0.2}), normalize(Vec3{0.1, 1, 0})};
  int c = 0;
  for (const PhaseFunction* ph : {gauss.get(), hg.get(), iso.get()})
    for (const Vec3& wo : wos)
      for (const double a : {0.3, 0.8}) {
        GuidedDirection gd;
        REQUIRE(gd.init(&mix, a, -wo, vmf_kappa_for_mean_cosine(ph->mean_cosine())));
        // The product part alone, then the whole one-sample mixture.
        const double pg = chi2_sphere([&](Sampler& s) { return gd.sample_guide(s); },
                                      [&](const Vec3& d) { return gd.guide_pdf(d); }, 300000, 10 + c, -wo);
        const double pm = chi2_sphere(
            [&](Sampler& s) {
              double v;
              const Vec3 d = gd.sample(*ph, wo, s, &v);
              REQUIRE(v == Approx(ph->eval(-d, wo)).epsilon(1e-12));  // the phase value it reports
              return d;
            },
            [&](const Vec3& d) { return gd.pdf(d, ph->eval(-d, wo)); }, 100000, 20 + c, -wo);
        INFO(ph->name() << " wo " << wo.x << "," << wo.y << "," << wo.z << " a " << a << ": p = " << pg << ", " << pm);
        CHECK(pg > 1e-4);
        CHECK(pm > 1e-4);
        // The light side's evaluation (CameraGuide) is the same density.
        const CameraGuide cg{nullptr, a, vmf_kappa_for_mean_cosine(ph->mean_cosine())};
        const Vec3 d = normalize(Vec3{0.3, 0.4, -0.5});
        CHECK(cg.pdf(&mix, wo, d, ph->eval(-d, wo)) == Approx(gd.pdf(d, ph->eval(-d, wo))).epsilon(1e-12));
        ++c;
      }
}

TEST_CASE("guide EM: recovers a known two-lobe mixture", "[pathtracer][guiding]") {
  VmfMixture truth;
  truth.n = 2;
  truth.lobe[0] = {normalize(Vec3{1, 0, 0.2}), 30};
  truth.lobe[1] = {normalize(Vec3{0, 1, -1}), 5};
  truth.weight[0] = 0.7, truth.weight[1] = 0.3;
  truth.finish();
  std::vector<GuideSample> smp;
  Sampler s(5, 6, 7);
  for (int i = 0; i < 20000; ++i) {
    const int k = s.next() < 0.7 ? 0 : 1;
    const double u = s.next();
    const Vec3 d = truth.lobe[k].sample(u, s.next());
    // Weights that vary, with the same expected distribution.
    const float w = static_cast<float>(0.5 + s.next());
    smp.push_back({{0, 0, 0}, {float(d.x), float(d.y), float(d.z)}, w});
  }
  GuideFitOptions fo;
  fo.lobes = 2;
  fo.iterations = 40;
  const VmfMixture fit = GuideField::fit_mixture(smp.data(), smp.size(), fo);
  REQUIRE(fit.n == 2);
  const int a = fit.weight[0] > fit.weight[1] ? 0 : 1, b = 1 - a;
  CHECK(fit.weight[a] == Approx(0.7).margin(0.03));
  CHECK(dot(fit.lobe[a].mu, truth.lobe[0].mu) > std::cos(0.03));
  CHECK(dot(fit.lobe[b].mu, truth.lobe[1].mu) > std::cos(0.1));
  CHECK(fit.lobe[a].kappa == Approx(30).epsilon(0.1));
  CHECK(fit.lobe[b].kappa == Approx(5).epsilon(0.15));
  // With more lobes than the data need the fitted density is still the same.
  fo.lobes = 4;
  const VmfMixture fit4 = GuideField::fit_mixture(smp.data(), smp.size(), fo);
  // (where the density is: the far tails rest on few samples).
  const Vec3 off0 = normalize(truth.lobe[0].mu + Vec3{0, 0.2, 0}), off1 = normalize(truth.lobe[1].mu + Vec3{0.4, 0, 0});
  for (const Vec3& d : {truth.lobe[0].mu, truth.lobe[1].mu, off0, off1})
    CHECK(fit4.pdf(d) == Approx(truth.pdf(d)).epsilon(0.15));
}

TEST_CASE("guide training: the same field for 1 and 2 threads, cells where the light is", "[pathtracer][guiding]") {
  const Scene sc = ptt::scene_from(
      {{"medium", {{"sigma_t", 1.0}, {"albedo", 0.9}}},
       {"phase", {{"type", "gaussian"}, {"B", 0.05}}},
       {"beams", nlohmann::json::array({{{"position", {-4, 0, 0}}, {"direction", {1, 0, 0}}, {"B_l", 0.005}}})},
       {"camera", {{"position", {0, 0, 8}}, {"look_at", {0, 0, 0}}, {"up", {0, 1, 0}}, {"fov_deg", 60}, {"width", 8}, {"height", 6}}}});
  const Geometry geo = sc.make_geometry();
  const PathTracerOptions opt;
  const TracingContext ctx(sc, geo, opt);
  const std::vector<BeamLine> lines{BeamLine(ctx, sc.beams[0])};
  GuideFitOptions fo;
  fo.leaf_samples = 500;
  auto train = [&](int threads) {
    ThreadLimit limit(threads);
    return train_guide(ctx, lines, 9, 3000, fo);
  };
  const GuideField a = train(1), b = train(2);
  REQUIRE(a.leaves() > 16);
  CHECK(a.leaves() == b.leaves());
  CHECK(a.guided_leaves() == a.leaves());
  Sampler s(1, 2, 3);
  for (int i = 0; i < 200; ++i) {
    const Vec3 x{-6 + 14 * s.next(), -4 + 8 * s.next(), -4 + 12 * s.next()};
    const VmfMixture* ma = a.find(x);
    const VmfMixture* mb = b.find(x);
    REQUIRE(ma);
    REQUIRE(mb);
    const Vec3 d = normalize(Vec3{s.next() - 0.5, s.next() - 0.5, s.next() - 0.5});
    CHECK(ma->pdf(d) == mb->pdf(d));  // bit-identical
  }
  // On the beam axis past the source the scattered light still travels
  // along the beam: the guide sends the camera walk back toward the source.
  const VmfMixture* m = a.find({0, 0, 0});
  REQUIRE(m);
  CHECK(m->pdf({-1, 0, 0}) > 5 * m->pdf({1, 0, 0}));
}

TEST_CASE("join thinning: the table bounds the phase function and the roulette's mean weight is one",
          "[pathtracer][guiding]") {
  const auto gauss = make_gaussian_phase(0.05), narrow = make_gaussian_phase(0.005), hg = make_henyey_greenstein_phase(0.6);
  for (const PhaseFunction* ph : {gauss.get(), narrow.get(), hg.get()}) {
    const JoinThinning thin(*ph, 0.01);
    REQUIRE(thin.on());
    for (double c1 = -1; c1 <= 1; c1 += 0.0137)
      for (const double c2 : {-0.3, 0.5, 0.9, 0.99, 0.999, 1.0}) {
        const double q = thin.keep(c1, c2);
        REQUIRE(q > 0);
        REQUIRE(q <= 1);
        // roulette(u) is 1/q for u < q and 0 above (1 for q = 1): E = q / q = 1.
        INFO(ph->name() << " c1 " << c1 << " c2 " << c2 << " q " << q);
        const float f1 = float(c1), f2 = float(c2);
        if (q >= 1) {
          CHECK(thin.roulette(f1, f2, 0.0) == 1.0);
          CHECK(thin.roulette(f1, f2, 0.999999) == 1.0);
        } else {
          CHECK(thin.roulette(f1, f2, 0.0) == Approx(1 / q).epsilon(1e-12));
          CHECK(thin.roulette(f1, f2, q * (1 - 1e-9)) == Approx(1 / q).epsilon(1e-12));
          CHECK(thin.roulette(f1, f2, q * (1 + 1e-9)) == 0.0);
          CHECK(thin.roulette(f1, f2, 0.999999) == 0.0);
        }
      }
    // The monotone lobes: the table is at least the function in its bin, so
    // keep(c, 1) >= ph(theta) / (eps ph(0)) (10%: the float cosine may fall
    // into the next bin).
    for (double theta = 0; theta < kPi; theta += 0.001) {
      const double bound = std::min(1.0, ph->eval_theta(theta) / (0.01 * ph->eval_theta(0)));
      INFO(ph->name() << " theta " << theta);
      CHECK(thin.keep(std::cos(theta), 1.0) >= 0.9 * bound);
    }
  }
  CHECK_FALSE(JoinThinning(*gauss, 0).on());
}
