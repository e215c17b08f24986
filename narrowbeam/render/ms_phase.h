#pragma once
// The multiply scattered phase function P_MS of Eqs. 30-33 and the reading
// of those equations this project uses (docs/paper-notes.md, "Multiply
// scattered phase function (Eqs. 30-33)"):
//   P_MS(theta; l) = k(theta / sqrt(u)) / N(u),  u = 1 - exp(-l),
// N(u) = 2 pi int_0^pi k(theta / sqrt u) sin theta d theta (normalised on the sphere).
//
// Eq. 33, which point r_z is: light found at beam-frame position (r, z) is
// taken to have left the axis at r_z = (0, 0, z/3): for a pencil beam with
// constant scattering power the Fermi-Eyges mean direction at (r, z) is
// 3 r / (2 z) (<r.theta>/<r^2> = (T z^2/2)/(T z^3/3)), i.e. it points away
// from z/3. So s_hat = (r_hat - r_z)/|r_hat - r_z| and Eq. 31's
// d = z' + d_2 = z/3 + |r_hat - r_z| (length). l counts the column along that
// path: zeta_path = zeta(z) d / z.
//
//  * "transport" (default): k(phi) = exp(-phi^2 / 2), l = sigma_s (1 - g) zeta_path.
//    k is a base kernel with <theta^2> = 2 (the asymptotic spread), so P_MS has
//    <theta^2> = 2 (1 - exp(-l)): the small-angle limit of the l = 1
//    Goudsmit-Saunderson term <cos> = exp(-sigma_s (1 - g) s); it broadens
//    with depth as multiple scattering does.
//  * "literal": k = p (the scene's phase function, argument clamped to pi),
//    l = sigma_s zeta_path, as printed. It is narrower than p and tends to p.
// theta is the angle between s_hat and the direction of the light toward the
// camera. Both are offered so that compare can let the path tracer judge.
#include <vector>

#include "core/physics/phase.h"
#include "render/render_setup.h"

namespace bs::nb {

class MsPhase {
 public:
  MsPhase(MsReading reading, const PhaseFunction& p, double sigma_s);
  // Optical-length factor: l = factor() * zeta_path.
  double factor() const { return factor_; }
  // P_MS(theta; l), 1/sr.
  double eval(double theta, double l) const;
  // exp(log_factor) * P_MS(theta; l), sharing one exp with the kernel.
  double eval_scaled(double theta, double l, double log_factor) const;
  MsReading reading() const { return reading_; }
  // The table behind inv_norm and its bounds (for the vector march, ms_kernel.h).
  const std::vector<double>& norm_table() const { return table_; }
  static double u_min();

 private:
  double kernel(double phi) const;
  // 1 / N(u) by interpolation of the table of u / N(u); u in [kUmin, 1], inv_u = 1 / u.
  double inv_norm(double u, double inv_u) const;
  MsReading reading_;
  const PhaseFunction& p_;
  double factor_;
  std::vector<double> table_;  // u / N(u) on a uniform grid in u^(1/4)
};

}  // namespace bs::nb
