#pragma once
// A guided walk's direction density at a medium vertex (options.h
// guide_camera / guide_light): one-sample MIS of the phase function and the
// product of a lobe standing in for the phase function with the cell's
// learned mixture g (guide_field.h),
//   p(d) = (1 - a) phase(d) + a f_p(d) g(d) / Z,   Z = int f_p g,
// d the direction the walk goes on in, phase(d) the phase value of that turn,
// f_p the vMF lobe about the walk's forward direction (the camera walk: -wo,
// wo the propagation direction of the light leaving the vertex toward the
// camera; the light walk: its propagation direction) with the phase
// function's mean cosine (vmf.h). The product turns a walk toward the guide
// only as far as the phase function lets it, which is what forward
// scatterers need: a guide lobe 90 degrees off the phase lobe would be
// sampled in vain. The phase part (1 - a) bounds phase / p by 1 / (1 - a).
//
// The walk's throughput uses p(d), so the estimator stays unbiased whatever g
// is (p > 0 wherever the phase function is). The camera walk's densities in
// path_mis.h are p too (CameraGuide evaluates it for the light side); the
// light walk's stay the phase function's (light_walk.h says why).
// Units: p in 1/sr.
#include "core/physics/phase.h"
#include "core/util/rng.h"
#include "pathtracer/guide_field.h"

namespace bs::pt {

struct GuidedDirection;
// Z = int f_p g = sum_k w_k C_p C_k e^{r_k - kp - k_k} / C(r_k), r_k = |kp mp + k_k mu_k|
// (vmf.h: the product of two lobes); fills gd's sampling lobes if gd is given.
inline double product_norm(const VmfMixture& mix, const Vec3& mp, double kp, double cp, GuidedDirection* gd);

struct GuidedDirection {
  const VmfMixture* g = nullptr;  // nullptr: p = phase
  double a = 0;                   // the guide's share of the samples
  Vec3 mp;                        // the phase lobe's mean (axis)
  double kp = 0, cp = 0;          // its concentration and vmf_norm(kp)
  double inv_z = 0;               // 1 / Z
  // The product's lobes, for sampling: mean, concentration, cumulative weight.
  Vec3 pmu[VmfMixture::kMaxLobes];
  double pk[VmfMixture::kMaxLobes], pcdf[VmfMixture::kMaxLobes];

  // Sets up the density at a vertex of cell mixture g (may be null); axis:
  // the phase function's forward direction in the walk's own convention (the
  // camera walk: -wo; the light walk: its propagation direction), kappa_p the
  // phase lobe's concentration. Returns false (and leaves p = phase) when the
  // product has no usable mass.
  bool init(const VmfMixture* mix, double share, const Vec3& axis, double kappa_p) {
    g = nullptr;
    if (!mix || !(share > 0)) return false;
    mp = axis;
    kp = kappa_p;
    cp = vmf_norm(kp);
    const double z = product_norm(*mix, mp, kp, cp, this);
    if (!(z > 0) || !std::isfinite(z)) return false;
    g = mix;
    a = share;
    inv_z = 1 / z;
    return true;
  }
  // The guided part's density f_p(d) g(d) / Z (0 when off).
  double guide_pdf(const Vec3& d) const {
    if (!g) return 0.0;
    return cp * std::exp(kp * (dot(mp, d) - 1)) * g->pdf(d) * inv_z;
  }
  // p(d), given the phase value phase(-d, wo) the caller has.
  double pdf(const Vec3& d, double phase_value) const {
    return g ? (1 - a) * phase_value + a * guide_pdf(d) : phase_value;
  }
  // A direction of p for the camera walk (axis -wo): the guided part's with
  // probability a, else the phase function's; *phase_value = phase(-d, wo).
  // Unguided it draws exactly what ph.sample does, from the same random numbers.
  Vec3 sample(const PhaseFunction& ph, const Vec3& wo, Sampler& s, double* phase_value) const {
    if (g && s.next() < a) {
      const Vec3 d = sample_guide(s);
      *phase_value = ph.eval(-d, wo);
      return d;
    }
    const PhaseSample ps = ph.sample(wo, s);
    *phase_value = ps.value;
    return -ps.wo;
  }
  // The same for the light walk (axis din): *phase_value = phase(din, d).
  Vec3 sample_forward(const PhaseFunction& ph, const Vec3& din, Sampler& s, double* phase_value) const {
    if (g && s.next() < a) {
      const Vec3 d = sample_guide(s);
      *phase_value = ph.eval(din, d);
      return d;
    }
    const PhaseSample ps = ph.sample(din, s);
    *phase_value = ps.value;
    return ps.wo;
  }
  // A direction from the guided part (call only when g is set).
  Vec3 sample_guide(Sampler& s) const {
    const double u = s.next() * pcdf[g->n - 1];
    int k = 0;
    while (k < g->n - 1 && u >= pcdf[k]) ++k;
    const VmfLobe lobe{pmu[k], pk[k]};
    const double u1 = s.next(), u2 = s.next();
    return lobe.sample(u1, u2);
  }
};

inline double product_norm(const VmfMixture& mix, const Vec3& mp, double kp, double cp, GuidedDirection* gd) {
  double z = 0;
  for (int k = 0; k < mix.n; ++k) {
    const VmfLobe& l = mix.lobe[k];
    const Vec3 v = mp * kp + l.mu * l.kappa;
    const double r = length(v);
    z += mix.weight[k] * cp * mix.norm[k] * std::exp(r - kp - l.kappa) / vmf_norm(r);
    if (gd) {
      gd->pmu[k] = r > 0 ? v / r : mp;
      gd->pk[k] = r;
      gd->pcdf[k] = z;
    }
  }
  return z;
}

// The camera walk's direction density at x for light leaving along wo, in
// direction d with phase value phase(-d, wo): what the light side needs for
// the camera's densities of its vertices.
struct CameraGuide {
  const GuideField* field = nullptr;  // nullptr: guiding off
  double share = 0, kappa_p = 0;
  double pdf(const VmfMixture* mix, const Vec3& wo, const Vec3& d, double phase_value) const {
    if (!mix) return phase_value;
    const Vec3 mp = -wo;  // the camera walk's axis
    const double cp = vmf_norm(kappa_p);
    const double z = product_norm(*mix, mp, kappa_p, cp, nullptr);
    if (!(z > 0) || !std::isfinite(z)) return phase_value;
    return (1 - share) * phase_value + share * cp * std::exp(kappa_p * (dot(mp, d) - 1)) * mix->pdf(d) / z;
  }
  const VmfMixture* find(const Vec3& x) const { return field ? field->find(x) : nullptr; }
};

// The light walk's guide (light_walk.h): a field over light-propagation
// directions learned from camera walks (guide_train.h), used as a product
// with the phase lobe about the light's propagation direction.
struct LightGuide {
  const GuideField* field = nullptr;  // nullptr: guiding off
  double share = 0, kappa_p = 0;
};

}  // namespace bs::pt
