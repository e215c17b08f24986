#pragma once
// Error of a method's output x against a reference ref over a region
// (docs/compare-output.md). With the region's elements i:
//   rel_rms     = sqrt(sum (x_i - ref_i)^2) / sqrt(sum ref_i^2)
//   rel_i       = |x_i - ref_i| / max(|ref_i|, eps_floor),
//                 eps_floor = floor_fraction * max_i |ref_i|
//   max_rel     = max_i rel_i;  p95_rel = 95th percentile of rel_i, linear
//                 interpolation between order statistics (numpy's default)
//   noise_floor = sqrt(sum var_ref_i) / sqrt(sum ref_i^2): the rel_rms an
//                 exact method would show against this reference (in expectation
//                 of the squared error)
//   method_noise = the same with the method's own variance (Monte Carlo methods)
//   above_noise = rel_rms > factor * noise_floor
//   rel_rms_se  = standard error of rel_rms from the noise of both inputs:
//                 with d_i = x_i - ref_i and v_i = var_ref_i + var_x_i,
//                 se(rel_rms^2) = sqrt(4 sum d_i^2 v_i + 2 sum v_i^2) / sum ref_i^2
//                 (Gaussian errors), se(rel_rms) = se(rel_rms^2) / (2 rel_rms).
//                 How much rel_rms would move with another seed; what
//                 `compare regress` allows an error to grow by.
//   rel_bias    = sqrt(max(0, sum d_i^2 - sum var_ref_i - sum var_x_i) /
//                      (sum ref_i^2 - sum var_ref_i))
//               = sqrt(max(0, rel_rms^2 - noise_floor^2 - method_noise^2) / (1 - noise_floor^2)):
//                 the error with both inputs' noise taken out, the method's
//                 systematic error ||bias|| / ||truth||. Numerator and
//                 denominator are each unbiased (E[d_i^2] = bias_i^2 + var_ref_i
//                 + var_x_i, E[ref_i^2] = truth_i^2 + var_ref_i, and each var is
//                 an unbiased batch estimate); NaN if the denominator is not
//                 positive (a reference that is all noise). Its standard error
//                 uses the Gaussian Var(d_i^2) = 4 bias_i^2 v_i + 2 v_i^2 with
//                 bias_i^2 estimated as max(0, d_i^2 - v_i): se(bias^2) =
//                 sqrt(4 sum max(0, d_i^2 - v_i) v_i + 2 sum v_i^2) / (sum ref_i^2
//                 - sum var_ref_i), rel_bias_se = se(bias^2) / (2 rel_bias), or
//                 sqrt(se(bias^2)) where rel_bias is 0. (rel_rms_se, with d_i^2
//                 in place of bias_i^2, is larger: it stays as `compare regress`
//                 uses it.) What to read when above_noise is false: a reference
//                 too short to separate the error still gives its size.
//   error       = rel_bias, the headline error. error_lo, error_hi: its 95%
//                 interval, by Fieller's method for the ratio rho = error^2 =
//                 S / T of the two unbiased sums S = sum d_i^2 - sum var_ref_i -
//                 sum var_x_i and T = sum ref_i^2 - sum var_ref_i: the rho with
//                 (S - rho T)^2 <= z^2 Var(S - rho T), z = 1.96, where
//                 Var(S - rho T) = V_S - 2 rho C + rho^2 V_T from the Gaussian
//                 moments per element (v_i = var_ref_i + var_x_i, b_i the bias,
//                 t_i the truth):
//                   Var(d_i^2) = 4 b_i^2 v_i + 2 v_i^2,  Var(ref_i^2) = 4 t_i^2 var_ref_i + 2 var_ref_i^2,
//                   Cov(d_i^2, ref_i^2) = 2 var_ref_i^2 - 4 b_i t_i var_ref_i,
//                 the sums of b_i^2 v_i, t_i^2 var_ref_i and b_i t_i var_ref_i
//                 estimated without bias from (d_i^2 - v_i) v_i, (ref_i^2 -
//                 var_ref_i) var_ref_i and (d_i ref_i + var_ref_i) var_ref_i, with
//                 the noise of the variance estimates themselves (a variance of
//                 the mean from k batches has Var = 2 var^2 / dof, dof = k - 1;
//                 VarianceDof, 0 = taken as exact) corrected for and counted: it
//                 enters S and T alike for the reference. Solving the quadratic in rho and taking square
//                 roots (rho < 0 clipped to 0) gives the interval; it is
//                 unbounded above (error_hi = +inf, null in JSON) when T itself is
//                 not clearly positive (the reference is mostly noise). Unlike
//                 error +- 1.96 se it stays honest near 0 and where the noise is
//                 the size of the error (tests/compare/test_metrics_interval.cpp
//                 holds its coverage by simulation).
//   resolved    = error_hi - error_lo <= 2 max(resolve_width, resolve_fraction * error):
//                 the interval is narrow enough to rank the method. The verdict
//                 to read; above_noise stays in the rows for older readers only.
//   rel_mse     = mean_i (x_i - ref_i)^2 / (ref_i^2 + eps_floor^2): the per-pixel
//                 relative MSE of the rendering literature (its epsilon here the
//                 region's eps_floor, so that it scales with the image);
//   rel_mse_bias = mean_i ((x_i - ref_i)^2 - var_ref_i - var_x_i) / (ref_i^2 +
//                 eps_floor^2): the same with both inputs' noise taken out of the
//                 numerator (unbiased there; the denominator is the reference's,
//                 as the literature takes it). Can be slightly negative for an
//                 exact method against a noisy reference.
//   flip        = mean HDR-FLIP (compare/flip.h) of the candidate image against the
//                 reference, every pixel, the papers' default viewing (67 pixels per
//                 degree), grey as R = G = B; images only. It has no noise correction
//                 (a noisy reference raises it too): compare it between rows scored
//                 against one reference. NaN (null) for Psi rows, for non-finite or
//                 negative values and for an all-black reference.
// A non-finite x_i makes rel_rms, rel_bias, max_rel and p95_rel NaN (null in JSON) and
// above_noise true: a broken output is never reported as accurate.
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "core/util/image.h"
#include "flip.h"
#include "core/scene/scene.h"
#include "sweep.h"
#include "vocabulary.h"

namespace bs::cmp {

struct Region {
  std::vector<uint8_t> mask;  // 1 = scored
  std::string description;    // for the results row
};

// image: every pixel. psi: every (z, r) bin outside the axis (MetricsSpec:
// inner edge j dr >= psi_axis_radius, or j >= psi_axis_bins): bins at the axis
// hold the 1/r spike, whose bin average is dominated by how each method
// resolves the singularity, not by the physics compared. dr is the Psi grid's
// r bin width (length units; psi_dr_of reads it from an output), needed by
// the radius rule only (without it the radius rule leaves out one bin).
Region make_region(OutputKind kind, int width, int height, const MetricsSpec& m, double dr = 0);

// The r bin width of a Psi output, from its "scene" metadata (psi.r_max /
// psi.nr); 0 when the output does not say.
double psi_dr_of(const Image& out);

struct Metrics {
  double rel_rms = 0, max_rel = 0, p95_rel = 0, noise_floor = 0, method_noise = 0, rel_rms_se = 0;
  double rel_bias = 0, rel_bias_se = 0;
  double rel_mse = 0, rel_mse_bias = 0;
  double flip = std::numeric_limits<double>::quiet_NaN();  // images only; see above
  double eps_floor = 0;  // floor_fraction * max |ref| over the region: max_rel's smallest denominator
  double error = 0, error_lo = 0, error_hi = 0;  // error = rel_bias; [lo, hi] its 95% interval
  bool above_noise = false;
  bool resolved = false;
  size_t elements = 0, non_finite = 0;
};

// Degrees of freedom of each input's variance estimate (passes - 1 for the
// path tracer, batches - 1 for photon counting; the outputs' `variance_dof`
// metadata); 0 = unknown, the variance is then taken as exact.
struct VarianceDof {
  double x = 0, ref = 0;
};

Metrics compute_metrics(const std::vector<float>& x, const std::vector<float>* x_var, const std::vector<float>& ref,
                        const std::vector<float>* ref_var, const Region& region, const MetricsSpec& m,
                        VarianceDof dof = {});

// Fieller's 95% interval [lo, hi] of rho = S / T from Var(S - rho T) =
// v_s - 2 rho c + rho^2 v_t (see above), clipped to rho >= 0; hi = +inf
// when T is not clearly positive. Exposed for the tests.
std::pair<double, double> fieller_interval(double S, double T, double v_s, double c, double v_t, double z = 1.959963984540054);

// HDR-FLIP of x against ref (width x height grey images): the map and its
// mean, or nothing where FLIP is not defined (see flip above); image_flip is
// its mean or NaN.
std::optional<FlipResult> image_flip_map(const std::vector<float>& x, const std::vector<float>& ref, int width,
                                         int height);
double image_flip(const std::vector<float>& x, const std::vector<float>& ref, int width, int height);

// Two-sided z threshold for a family-wise alpha over n comparisons (Sidak).
double sidak_z(double alpha, size_t n);

// The variance-estimate degrees of freedom an output's metadata records (0 if none).
double variance_dof_of(const Image& out);

// A reference's own noise floor over the metric region of its kind (what an
// exact method would score as rel_rms), from its value plane and variance
// plane; +inf without a variance plane. What target-noise references aim at.
double reference_noise_floor(OutputKind kind, int width, int height, const std::vector<float>& value,
                             const std::vector<float>* var, const MetricsSpec& m, double dr = 0);

// The metrics as the fields of a results row (docs/compare-output.md):
// error, error_lo, error_hi, resolved, rel_rms, rel_rms_se, rel_bias, rel_bias_se, max_rel, p95_rel, noise_floor,
// above_noise, method_noise (null unless the method has a variance) and
// elements; non-finite numbers are null.
nlohmann::json metrics_json(const Metrics& m, bool method_has_var);

// 95th (or any q in [0, 1]) percentile with linear interpolation; v is reordered.
double percentile(std::vector<double>& v, double q);

}  // namespace bs::cmp
