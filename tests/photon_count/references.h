#pragma once
// Independent reference answers for the photon_count tests (docs/paper-notes.md).
#include <cmath>

#include "core/util/math.h"
#include "core/util/quadrature.h"
#include "core/scene/scene.h"

namespace bs::pc::pct {

// Small-angle pencil beam (Fermi-Eyges, docs/paper-notes.md): scattered flux through the
// plane z and its mean square radius, for a Gaussian phase function of width B.
inline double fermi_eyges_M0(double z, double sigma_t, double sigma_s) {
  return std::exp(-(sigma_t - sigma_s) * z) - std::exp(-sigma_t * z);
}
inline double fermi_eyges_r2(double z, double sigma_t, double sigma_s, double B) {
  const double sigma_a = sigma_t - sigma_s, m0 = fermi_eyges_M0(z, sigma_t, sigma_s);
  if (!(m0 > 0)) return 0.0;
  const double m2 = integrate([&](double zp) {
                      const double u = z - zp;
                      return sigma_s * std::exp(-sigma_t * zp - sigma_a * u) * 4 * B * (u * u + sigma_s * u * u * u / 3);
                    }, 0, z, 1e-13).value;
  return m2 / m0;
}

// Diffusion theory (D = 1/3, sigma_t = 1) for isotropic albedo-1 scattering of
// a pencil beam's first collisions in a sphere of radius R_w with the vacuum
// boundary extrapolated by 0.7104 mfp (method of images), averaged over bin (i, j).
inline double diffusion_sphere_bin(const PsiGrid& g, int i, int j, double R_w) {
  const double Re = R_w + 0.7104;
  const double* x;
  const double* w;
  gauss_legendre(8, &x, &w);
  double sum = 0, vol = 0;
  for (int a = 0; a < 8; ++a)
    for (int b = 0; b < 8; ++b) {
      const double z = (i + 0.5 + 0.5 * x[a]) * g.dz(), r = (j + 0.5 + 0.5 * x[b]) * g.dr();
      auto green = [&](double zp) {
        const double image = zp > 1e-9 ? (Re / zp) / std::hypot(r, z - Re * Re / zp) : 1.0 / Re;
        return 3.0 / (4 * kPi) * (1.0 / std::hypot(r, z - zp) - image);
      };
      const double f = integrate([&](double zp) { return std::exp(-zp) * green(zp); }, 0, R_w, 1e-10).value;
      sum += w[a] * w[b] * r * f;
      vol += w[a] * w[b] * r;
    }
  return sum / vol;
}

}  // namespace bs::pc::pct
