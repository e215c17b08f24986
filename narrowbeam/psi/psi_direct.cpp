// `direct`: Eq. 15 integrated over s (docs/paper-notes.md, "Direct integration"):
//   Psi_d(z, r) = exp(-sigma_a zeta(z)) int_0^z E0(z') N(r; s2(z, z')) dz',
//   E0(z') = rho(z') sigma_s exp(-sigma_s zeta(z')), N the 2-D Gaussian of
//   per-axis variance s2 = 2 [B_l z^2 + B (z - z')^2 + X(z, z')],
//   X = A-hat(z, z') z^2 (paper) or sigma_s B int_{z'}^z rho(u) (z - u)^2 du (fermi-eyges).
// Its radial moments are M0 and M2 of the chosen variant with a Gaussian, not
// the heuristic, shape. Bin average: exact annulus average of N, adaptive
// Gauss-Kronrod over z' (1e-8 relative), 6-point Gauss-Legendre over the z bin,
// except the first z bin: there Psi_d ~ exp(-r^2 / (c z^2)) as z -> 0 (the
// Gaussians shrink to the axis), which the fixed rule misses by up to 2e-3, so
// the first bin is adaptive Gauss-Kronrod over z too (gk_adaptive.h, 1e-8
// relative, panels refined geometrically towards z = 0).
// zeta and rho are the scene's exact closed forms (not the axis table).
#include <cmath>
#include <functional>

#include "core/util/quadrature.h"
#include "gk_adaptive.h"
#include "psi_model.h"
#include "theory/step_moments.h"

namespace bs::nb {
namespace {

constexpr double kRelTol = 1e-8;
constexpr int kZNodes = 6;

// Average of a normalised 2-D Gaussian (per-axis variance s2) over the annulus [r0, r1].
double gaussian_annulus(double s2, double r0, double r1) {
  const double area = kPi * (r1 - r0) * (r1 + r0);
  if (!(s2 > 0)) return r0 == 0 ? 1.0 / area : 0.0;
  const double a = r0 * r0 / (2 * s2), b = r1 * r1 / (2 * s2);
  return std::exp(-a) * detail::one_minus_exp(b - a) / area;
}

class DirectModel final : public PsiModel {
 public:
  DirectModel()
      : PsiModel("direct", "2",  // 2: adaptive first z bin
                 "exact annulus average of each Gaussian; adaptive Gauss-Kronrod over z' to 1e-8 relative; "
                 "6-point Gauss-Legendre over each z bin, adaptive Gauss-Kronrod (1e-8 relative) over the first") {}
  void evaluate_row(const PsiContext& ctx, int i, double* row) const override {
    const PsiGrid& g = ctx.scene->psi;
    const AxisMedium& m = ctx.axis;
    const double *xs, *ws;
    gauss_legendre(kZNodes, &xs, &ws);
    const double z0 = i * g.dz(), dz = g.dz();
    for (int j = 0; j < g.nr; ++j) row[j] = 0;
    // The z' integral at depth z for r bin j, times the absorption exp(-sigma_a zeta(z)).
    const auto column = [&](double z, int j) {
      const double att = std::exp(-m.sigma_a * m.zeta(z));
      if (att == 0 || m.sigma_s == 0) return 0.0;
      return att * integrate(integrand(ctx, z, j), 0.0, z, kRelTol, 1e-300, 2000).value;
    };
    if (i == 0) {
      const double cuts[] = {0.0, dz / 4096, dz / 512, dz / 64, dz / 8, dz};
      for (int j = 0; j < g.nr; ++j)
        row[j] = integrate_gk([&](double z) { return column(z, j); }, cuts, 6, kRelTol, 1e-300, 128).value / dz;
      return;
    }
    for (int q = 0; q < kZNodes; ++q) {
      const double z = z0 + 0.5 * dz * (1 + xs[q]);
      const double att = std::exp(-m.sigma_a * m.zeta(z));
      if (att == 0 || m.sigma_s == 0) continue;
      for (int j = 0; j < g.nr; ++j)
        row[j] += 0.5 * ws[q] * att * integrate(integrand(ctx, z, j), 0.0, z, kRelTol, 1e-300, 2000).value;
    }
  }

 private:
  // The z' integrand of bin column j at depth z: E0(z') times the annulus average of N.
  static std::function<double(double)> integrand(const PsiContext& ctx, double z, int j) {
    const PsiGrid& g = ctx.scene->psi;
    const AxisMedium& m = ctx.axis;
    const bool homogeneous = ctx.scene->medium.homogeneous();
    const double rho0 = ctx.scene->medium.density.rho0;
    const double r0 = j * g.dr(), r1 = (j + 1) * g.dr();
    return [&ctx, &m, z, r0, r1, homogeneous, rho0](double zp) {
      const double rho = m.rho(zp);
      if (rho == 0) return 0.0;
      const double E0 = rho * m.sigma_s * std::exp(-m.sigma_s * m.zeta(zp));
      if (E0 == 0) return 0.0;
      double X;
      if (ctx.variant == M2Variant::Paper) {
        X = m.sigma_s * m.B * m.column(zp, z) * z * z;  // A-hat z^2, Eq. 16 with sigma_s
      } else if (homogeneous) {
        const double d = z - zp;
        X = m.sigma_s * m.B * rho0 * d * d * d / 3.0;
      } else {
        X = m.sigma_s * m.B *
            integrate([&](double u) { return m.rho(u) * (z - u) * (z - u); }, zp, z, 1e-10).value;
      }
      const double s2 = 2.0 * (m.B_l * z * z + m.B * (z - zp) * (z - zp) + X);
      return E0 * gaussian_annulus(s2, r0, r1);
    };
  }
};

}  // namespace

std::unique_ptr<PsiModel> make_direct_model() { return std::make_unique<DirectModel>(); }

}  // namespace bs::nb
