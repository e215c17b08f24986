// Beam parameters along the axis (paper Eqs. 22, 24, 40-54 with the fixes of
// docs/paper-notes.md). Both paths share the per-step rule of step_moments.h.
#include "beam_params.h"
#include "heuristic.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "core/util/error.h"
#include "step_moments.h"

namespace bs::nb {

using detail::J;
using detail::one_minus_exp;
using detail::step_moments;

Vec3 AxisMedium::point(double z) const {
  const BeamLight& b = scene->beams[beam];
  return b.position() + b.direction() * z;
}
double AxisMedium::rho(double z) const { return scene->medium.rho(point(z)); }
double AxisMedium::column(double z0, double z1) const {
  const BeamLight& b = scene->beams[beam];
  return scene->medium.column(Ray{b.position(), b.direction()}, z0, z1);
}
double AxisMedium::zeta(double z) const { return column(0, z); }

AxisMedium axis_medium(const Scene& scene, int beam) {
  if (beam < 0 || static_cast<size_t>(beam) >= scene.beams.size())
    throw InputError(fmt::format("{}: beam {}: no such beam", scene.source, beam));
  AxisMedium m;
  m.sigma_t = scene.medium.sigma_t;
  m.sigma_s = scene.medium.sigma_s;
  m.sigma_a = scene.medium.sigma_a;
  m.B = scene.phase->equivalent_B();
  m.B_l = scene.beams[beam].B_l();
  m.scene = &scene;
  m.beam = beam;
  return m;
}

namespace {

// The steps of the axis: exact column dU[j] of step j and zeta at each sample
// (compensated sum: no drift over 1e7 steps, no cancellation at jumps).
struct AxisSteps {
  double h = 0;
  std::vector<double> z, zeta, dU;
};

AxisSteps make_steps(const AxisMedium& m, int n, double length) {
  if (n < 1) throw InputError(fmt::format("axis samples: {} (need at least 1 step)", n));
  if (!(length > 0) || !std::isfinite(length)) throw InputError(fmt::format("axis length: {} (need > 0)", length));
  if (!m.scene) throw InputError("axis medium: no scene");
  AxisSteps s;
  s.h = length / n;
  s.z.resize(n + 1);
  s.zeta.resize(n + 1);
  s.dU.resize(n);
  double sum = 0, comp = 0;
  s.z[0] = 0;
  s.zeta[0] = 0;
  for (int j = 0; j < n; ++j) {
    const double za = j * s.h, zb = (j + 1 == n) ? length : (j + 1) * s.h;
    s.dU[j] = m.column(za, zb);
    const double y = s.dU[j] - comp, t = sum + y;  // Kahan
    comp = (t - sum) - y;
    sum = t;
    s.z[j + 1] = zb;
    s.zeta[j + 1] = sum;
  }
  return s;
}

// Bracket integral P(z) = int_0^z E0 [B_l z^2 + B (z - z')^2 + X] dz' (no
// absorption factor), X the variant's angular-diffusion term; and M0, msr from it.
void finish_sample(const AxisMedium& m, double z, double zeta, double S0, double P, BeamParams& bp) {
  const double att = std::exp(-m.sigma_a * zeta);
  bp.M0.push_back(att * S0);
  bp.M2.push_back(4.0 * att * P);
  const double msr = S0 > 0 ? std::max(0.0, 4.0 * P / S0) : 0.0;
  bp.msr.push_back(msr);
  const double beta = std::sqrt(1.5 * msr);
  bp.beta.push_back(beta);
  bp.alpha.push_back(beta > 0 ? att * S0 / (std::sqrt(2 * kPi) * beta) : 0.0);
  // Warm start from the previous sample: r_th / beta varies slowly along the axis.
  const size_t k = bp.r_th.size();
  const double guess = (k > 0 && bp.beta[k - 1] > 0 && std::isfinite(bp.r_th[k - 1])) ? bp.r_th[k - 1] / bp.beta[k - 1] : 0.0;
  bp.r_th.push_back(r_threshold_from(bp.alpha.back(), beta, bp.psi_th, guess));
  (void)z;
}

}  // namespace

BeamParams compute_beam_params(const AxisMedium& m, int n, double length, M2Variant variant, double psi_th) {
  const AxisSteps st = make_steps(m, n, length);
  BeamParams bp;
  bp.variant = variant;
  bp.dz = st.h;
  bp.psi_th = psi_th;
  bp.z = st.z;
  bp.zeta = st.zeta;
  for (auto* v : {&bp.M0, &bp.M2, &bp.msr, &bp.alpha, &bp.beta, &bp.r_th}) v->reserve(n + 1);
  const double h = st.h, ss = m.sigma_s, B = m.B, Bl = m.B_l;
  // Running sums about the current z (all terms >= 0):
  //   S0 = int E0 = F1, S1 = int E0 (z - z'), S2 = int E0 (z - z')^2 = z^2 F1 - 2 z F2 + F3,
  //   T = int E0 (zeta(z) - zeta(z')) = zeta F1 - F4,
  //   q_k = int rho(u) F1(u) (z - u)^k du (Fermi-Eyges: int E0(z') int_{z'}^z rho (z-u)^2 du dz' = q2).
  double S0 = 0, S1 = 0, S2 = 0, T = 0, q0 = 0, q1 = 0, q2 = 0;
  for (int i = 0; i <= n; ++i) {
    const double z = st.z[i];
    const double X = variant == M2Variant::Paper ? ss * B * z * z * T : ss * B * q2;
    finish_sample(m, z, st.zeta[i], S0, Bl * z * z * S0 + B * S2 + X, bp);
    if (i == n) break;
    const double hh = (i + 1 == n) ? length - z : h;
    const double dU = st.dU[i], x = ss * dU;
    const double e = std::exp(-ss * st.zeta[i]), F1 = one_minus_exp(ss * st.zeta[i]);
    const double mass = e * one_minus_exp(x);
    const auto sm = step_moments(x);
    S2 += 2 * hh * S1 + hh * hh * S0 + mass * hh * hh * sm.d2;
    S1 += hh * S0 + mass * hh * sm.d1;
    T += dU * S0 + mass * dU * sm.d1;
    if (variant == M2Variant::FermiEyges) {
      q2 += 2 * hh * q1 + hh * hh * q0 + dU * hh * hh * (F1 / 3 + e * J(2, x));
      q1 += hh * q0 + dU * hh * (F1 / 2 + e * J(1, x));
      q0 += dU * (F1 + e * J(0, x));
    }
    S0 = one_minus_exp(ss * st.zeta[i + 1]);  // == S0 + mass to rounding, exact as in Eq. 22
  }
  return bp;
}

std::vector<double> M2_direct(const AxisMedium& m, const std::vector<double>& z, M2Variant variant) {
  if (z.size() < 2) throw InputError("M2_direct: need at least two samples");
  const int n = static_cast<int>(z.size()) - 1;
  const AxisSteps st = make_steps(m, n, z.back());
  const double h = st.h, ss = m.sigma_s, B = m.B, Bl = m.B_l;
  std::vector<double> mass(n), zbar(n), zetabar(n), var(n), e(n), F1(n);
  for (int j = 0; j < n; ++j) {
    const double x = ss * st.dU[j];
    e[j] = std::exp(-ss * st.zeta[j]);
    F1[j] = one_minus_exp(ss * st.zeta[j]);
    mass[j] = e[j] * one_minus_exp(x);
    const auto sm = step_moments(x);
    zbar[j] = st.z[j + 1] - h * sm.d1;
    zetabar[j] = st.zeta[j + 1] - st.dU[j] * sm.d1;
    var[j] = h * h * sm.var();
  }
  std::vector<double> M2(n + 1, 0.0);
  for (int i = 0; i <= n; ++i) {
    const double zi = st.z[i];
    double sum = 0;
    for (int j = 0; j < i; ++j) {
      double bracket;
      if (variant == M2Variant::Paper) {
        // Eq. 24's bracket as printed, Eqs. 16-18 with sigma_s (docs/paper-notes.md), plus the
        // in-step variance of z' (the bracket is quadratic in z' with coefficient B).
        const double Ahat = ss * B * (st.zeta[i] - zetabar[j]);
        const double Sigma2 = B + Bl + Ahat;
        const double C2 = B * zbar[j] * zbar[j] * (Bl + Ahat) / Sigma2;  // = B z'^2 (1 - B / Sigma^2)
        const double a = zi - B * zbar[j] / Sigma2;
        bracket = C2 + a * a * Sigma2 + B * var[j];
      } else {
        const double d = zi - zbar[j];
        bracket = Bl * zi * zi + B * (d * d + var[j]);
      }
      sum += mass[j] * bracket;
    }
    if (variant == M2Variant::FermiEyges) {
      // sigma_s B int_0^z rho(u) F1(u) (z - u)^2 du, step by step.
      double q = 0;
      for (int k = 0; k < i; ++k) {
        const double x = ss * st.dU[k], D = zi - st.z[k + 1];
        q += st.dU[k] * (F1[k] * (D * D + D * h + h * h / 3) +
                         e[k] * (D * D * J(0, x) + 2 * D * h * J(1, x) + h * h * J(2, x)));
      }
      sum += ss * B * q;
    }
    M2[i] = 4.0 * std::exp(-m.sigma_a * st.zeta[i]) * sum;
  }
  return M2;
}

std::vector<double> M2_running_F(const AxisMedium& m, int n, double length) {
  const AxisSteps st = make_steps(m, n, length);
  const double h = st.h, ss = m.sigma_s, B = m.B, Bl = m.B_l;
  std::vector<double> M2(n + 1);
  double F1 = 0, F2 = 0, F3 = 0, F4 = 0;  // Eqs. 41-44 (E0 in F4, docs/paper-notes.md)
  for (int i = 0; i <= n; ++i) {
    const double z = st.z[i], zeta = st.zeta[i];
    // Eq. 40 with z^2 on F1 and F4: the bracket is M2 itself, not an increment.
    M2[i] = 4.0 * std::exp(-m.sigma_a * zeta) *
            ((B + Bl + ss * B * zeta) * z * z * F1 - 2 * B * z * F2 + B * F3 - ss * B * z * z * F4);
    if (i == n) break;
    const double x = ss * st.dU[i];
    const double mass = std::exp(-ss * zeta) * one_minus_exp(x);
    const auto sm = step_moments(x);
    const double zb = st.z[i + 1] - h * sm.d1, zetab = st.zeta[i + 1] - st.dU[i] * sm.d1;
    F1 += mass;
    F2 += mass * zb;
    F3 += mass * (zb * zb + h * h * sm.var());
    F4 += mass * zetab;
  }
  return M2;
}

BeamParams::At BeamParams::at(double zq) const {
  if (z.empty()) return {0, 0, 0, 0, 0, 0};
  const int n = static_cast<int>(z.size()) - 1;
  if (!(zq > 0)) return {zeta[0], M0[0], M2[0], alpha[0], beta[0], r_th[0]};
  if (n == 0 || zq >= z.back()) return {zeta[n], M0[n], M2[n], alpha[n], beta[n], r_th[n]};
  const int k = std::min(n - 1, static_cast<int>(zq / dz));
  const double w = std::clamp((zq - z[k]) / (z[k + 1] - z[k]), 0.0, 1.0);
  auto lerp = [&](const std::vector<double>& v) { return v[k] + w * (v[k + 1] - v[k]); };
  const double rt = (std::isinf(r_th[k]) || std::isinf(r_th[k + 1])) ? kInf : lerp(r_th);
  return {lerp(zeta), lerp(M0), lerp(M2), lerp(alpha), lerp(beta), rt};
}

AxisSampling choose_axis_samples(const AxisMedium& m, int requested, double length) {
  AxisSampling a;
  const double tau = m.sigma_t * m.zeta(length);  // optical depth of the whole axis
  const double need = std::isfinite(tau) ? std::ceil(tau / kAxisTauStep) : kInf;
  if (requested != kDefaultAxisSamples) {
    a.samples = requested;
    if (need > requested)
      a.warning = fmt::format("narrowbeam: warning: axis_samples {} gives {:.3g} mean free paths per step (more than {}): "
                              "alpha and beta are interpolated coarsely, see axis_interpolation_error; {:.0f} would do",
                              requested, tau / requested, kAxisTauStep, need);
    return a;
  }
  a.samples = static_cast<int>(std::clamp(need, static_cast<double>(kDefaultAxisSamples), double{kMaxAutoAxisSamples}));
  if (need > kMaxAutoAxisSamples)
    a.warning = fmt::format("narrowbeam: warning: the axis is {:.3g} mean free paths long; {} samples give {:.3g} per "
                            "step (more than {}), see axis_interpolation_error",
                            tau, a.samples, tau / a.samples, kAxisTauStep);
  return a;
}

double axis_interpolation_error(const BeamParams& bp) {
  double worst = 0;
  const size_t n = bp.z.size();
  for (size_t k = 3; k + 1 < n; k += 2) {  // from k = 3: alpha(0) = 0 by definition (no light scattered yet)
    if (!(bp.alpha[k] > 1e-280)) continue;
    for (const std::vector<double>* v : {&bp.alpha, &bp.beta}) {
      const double mid = 0.5 * ((*v)[k - 1] + (*v)[k + 1]);
      worst = std::max(worst, std::abs(mid - (*v)[k]) / std::abs((*v)[k]));
    }
  }
  return 0.25 * worst;
}

BeamParams beam_params_for_scene(const Scene& scene, int beam, double min_length, std::string* warning) {
  const NarrowBeamOptions& o = scene.narrowbeam;
  const double L = std::max(o.axis_length, min_length);
  if (!(L > 0)) throw InputError(fmt::format("{}: narrowbeam.axis_length: the axis needs a positive length", scene.source));
  const AxisMedium m = axis_medium(scene, beam);
  const AxisSampling a = choose_axis_samples(m, o.axis_samples, L);
  if (warning) *warning = a.warning;
  return compute_beam_params(m, a.samples, L, o.m2_variant, o.psi_threshold);
}

}  // namespace bs::nb
