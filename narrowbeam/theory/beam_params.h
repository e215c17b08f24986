#pragma once
// Narrow beam theory along one beam axis (paper section 3, with the fixes of
// docs/paper-notes.md). Names follow the paper. Conventions:
//  * z: distance along the beam axis from the source (length); r: distance
//    from the axis (length). rho(z) = the scene density at beam.position + z * axis.
//  * zeta(z) = int_0^z rho (length), tau(z) = sigma_t zeta(z).
//  * M0(z) (Eq. 22): scattered flux through the plane at z per unit beam power.
//  * M2(z) (Eq. 24, corrected): second moment of |r| of that flux (length^2),
//    carrying exp(-sigma_a zeta) like M0; M2/M0 = <|r|^2>.
//  * Heuristic Psi(z, r) = alpha / r * G(r / beta), G(x) = erfc(x/sqrt 2)/2,
//    with beta^2 = (3/2) M2/M0, alpha = M0 / (sqrt(2 pi) beta) (docs/paper-notes.md).
//  * Quantities are per unit beam power; multiply by BeamLight::power().
#include <string>
#include <vector>

#include "core/scene/scene.h"

namespace bs::nb {

// The medium along one beam axis, sampled for the theory.
struct AxisMedium {
  double sigma_t = 1, sigma_s = 0, sigma_a = 1;  // cross sections, 1/length
  double B = 0;    // phase width parameter (PhaseFunction::equivalent_B), rad^2
  double B_l = 0;  // beam width parameter, rad^2
  const Scene* scene = nullptr;
  int beam = 0;
  double rho(double z) const;   // density at depth z
  double zeta(double z) const;  // exact column density, closed form
  double column(double z0, double z1) const;  // int_{z0}^{z1} rho, exact (length)
  Vec3 point(double z) const;   // world position of depth z on the axis
};
AxisMedium axis_medium(const Scene& scene, int beam);

// Beam parameters tabulated at z_i = i * dz, i = 0 .. n (n + 1 samples).
struct BeamParams {
  M2Variant variant = M2Variant::Paper;
  double dz = 0;
  std::vector<double> z, zeta, M0, M2;
  std::vector<double> msr;    // M2/M0 = <|r|^2> of the scattered flux, length^2, computed
                              // without the absorption factor so it stays finite where M0 underflows
  std::vector<double> beta;   // length; 0 where no light has scattered yet (zeta = 0 or sigma_s = 0),
                              // finite where M0 merely underflows (optical depths of 1e3 and more)
  std::vector<double> alpha;  // 1/length
  std::vector<double> r_th;   // boundary-tube radius (Eq. 55) for psi_th, length; 0 = no tube
                              // (alpha = 0: no scattered light); +inf when psi_th = 0 (no threshold)
  double psi_th = 0;          // threshold used for r_th, per unit power, 1/length^2

  // Values at any z >= 0 by linear interpolation of the table (clamped at the end).
  struct At { double zeta, M0, M2, alpha, beta, r_th; };
  At at(double z) const;
  double length() const { return z.empty() ? 0 : z.back(); }
};

// O(n) pre-process (running sums F1..F4 for the paper variant; the
// corresponding running sums for fermi-eyges). length = z_n.
BeamParams compute_beam_params(const AxisMedium& m, int n, double length, M2Variant variant, double psi_th);
// O(n^2) direct quadrature of Eq. 24 (the reference the O(n) path is tested against).
// z must be uniformly spaced from 0 (z_i = i dz), as returned in BeamParams::z; the
// same per-step rule as the O(n) path is used, so both agree to rounding.
std::vector<double> M2_direct(const AxisMedium& m, const std::vector<double>& z, M2Variant variant);

// Discretisation shared by both paths (beam_params.cpp): inside each step the
// density is replaced by its exact mean, so the scattered mass of a step is
// exact (M0 is the closed form of Eq. 22 at every sample, for any step) and
// first-scattering positions inside a step follow the resulting exponential.
// Exact for uniform media, second order in dz for smooth layered ones.

// The paper's literal O(n) form (Eqs. 40-51 as corrected in docs/paper-notes.md: cumulative
// F1..F4 about the origin, M2 = bracket, with E0 in F4), paper variant only.
// Algebraically equal to compute_beam_params' M2, which keeps the same running
// sums about the current z instead (only non-negative terms, no cancellation
// at density jumps). Kept as the form the paper prints, for tests and the benchmark.
std::vector<double> M2_running_F(const AxisMedium& m, int n, double length);

// The axis step (issue 16, item 15). alpha and beta are interpolated linearly
// between samples; with 2.4 mean free paths per step (z_max 1e4, 4096
// samples) the first Psi bins came out 5-44% low, silently. The default
// narrowbeam.axis_samples (kDefaultAxisSamples; the scene cannot tell a default
// from an explicit 4096) means automatic: at least 4096 samples and at most
// kAxisTauStep optical depth (sigma_t zeta) per step, up to kMaxAutoAxisSamples.
// Any other value is used as given, with a warning when a step is optically
// thicker than kAxisTauStep.
inline constexpr int kDefaultAxisSamples = 4096;
inline constexpr double kAxisTauStep = 0.25;
inline constexpr int kMaxAutoAxisSamples = 1 << 20;
struct AxisSampling {
  int samples = 0;      // steps to use
  std::string warning;  // "" or one line for stderr
};
AxisSampling choose_axis_samples(const AxisMedium& m, int requested, double length);
// Estimated relative interpolation error of alpha and beta in the table:
// the largest deviation of every odd sample from the line through its two
// neighbours (the error of a table of half the samples), relative to the
// sample's value, divided by 4 (second order in the step). Samples where
// alpha is 0 or below 1e-280 are skipped. Recorded as meta "axis_interpolation_error".
double axis_interpolation_error(const BeamParams& bp);

// Beam parameters of scene beam `beam` with the scene's narrowbeam options
// (m2_variant, axis_samples, psi_threshold); the axis covers
// max(narrowbeam.axis_length, min_length) (axis_length 0 = automatic: min_length).
// The samples follow choose_axis_samples; its warning goes to *warning if given.
BeamParams beam_params_for_scene(const Scene& scene, int beam, double min_length, std::string* warning = nullptr);

}  // namespace bs::nb
