#pragma once
// Moments of the first-scattering density inside one axis step, used by the
// pre-process (beam_params.cpp). Inside a step [z_j, z_j + h] the density is
// taken as its exact mean rho_bar = (zeta_{j+1} - zeta_j) / h, so that the
// scattered mass of the step is exact and E0 is an exponential in the step
// fraction t in [0, 1] with rate x = sigma_s (zeta_{j+1} - zeta_j):
//   E0(z_j + t h) h dt  proportional to  exp(-x t) dt.
// All functions are finite and accurate for x from 0 to +inf (series for
// small x, closed forms otherwise) so that steps of optical depth 1e-12 and
// 1e6 are both handled.
namespace bs::nb::detail {

// L_k(x) = int_0^1 (1 - t)^k exp(-x t) dt, k = 0, 1, 2.
double L(int k, double x);
// J_k(x) = int_0^1 (1 - exp(-x t)) (1 - t)^k dt, k = 0, 1, 2 (no cancellation as x -> 0).
double J(int k, double x);
// -expm1(-x) = 1 - exp(-x), written once for readability.
double one_minus_exp(double x);

// E[(1 - t)^k] under the density exp(-x t) on [0, 1]: the mean distance (in
// steps) from a first-scattering point to the step's end, and its square.
struct StepMoments {
  double d1, d2;  // E[1 - t], E[(1 - t)^2]
  double var() const { return d2 - d1 * d1; }
};
StepMoments step_moments(double x);

}  // namespace bs::nb::detail
