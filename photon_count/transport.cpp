#include "transport.h"

#include <algorithm>
#include <cmath>

#include "core/util/interrupt.h"
#include "core/util/progress.h"

namespace bs::pc {

PhotonTracer::PhotonTracer(const Scene& scene, const PhotonCountSettings& s, double deadline)
    : scene_(scene),
      beam_(scene.beams.at(static_cast<size_t>(scene.psi.beam))),
      density_(scene.medium.density),
      grid_(scene.psi),
      seed_(s.seed),
      sigma_t_(scene.medium.sigma_t),
      albedo_(scene.medium.albedo()),
      inv_sigma_t_(1.0 / scene.medium.sigma_t),
      inv_rho0_(density_.rho0 > 0 ? 1.0 / density_.rho0 : 0.0),
      analog_(s.absorption == Absorption::Analog),
      rr_weight_(s.roulette_weight * beam_.power()),
      rr_survival_(s.roulette_survival),
      far_roulette_(s.far_roulette),
      world_r2_(s.world_radius * s.world_radius),
      max_order_(s.max_order),
      max_collisions_(s.max_collisions),
      deadline_(deadline),
      cosine_at_(s.cosine_at),
      tallies_(s.tallies) {
  axis_local_ = beam_.frame().to_local(density_.axis);
  h_offset_ = dot(beam_.position(), density_.axis);
  margin_ = s.roulette_margin >= 0 ? s.roulette_margin : std::max(grid_.z_max, grid_.r_max);
  margin2_ = margin_ * margin_;
  // Automatic length: below albedo 0.999 the weight roulette ends the walks, and
  // a flat window (W = power: analog absorption beyond the margin) keeps every
  // weight <= power, so the totals stay well conditioned. At albedo ~1 nothing
  // else ends the walks and the window must rise with distance.
  if (s.far_length > 0) inv_far_length_ = 1.0 / s.far_length;
  else inv_far_length_ = albedo_ >= 0.999 ? 1.0 / std::max(0.25 * margin_, 1e-300) : 0.0;
  const std::string name = scene.phase->name();
  if (name == "henyey_greenstein") {
    phase_kind_ = std::abs(scene.phase->mean_cosine()) < 1e-4 ? PhaseKind::Isotropic : PhaseKind::HG;
    g_ = scene.phase->mean_cosine();
    hg_a_ = 1 - g_ * g_;
    hg_b_ = 1 - g_;
    hg_c_ = 2 * g_;
    hg_d_ = 1 + g_ * g_;
    hg_e_ = 1 / (2 * g_);
  } else if (name == "isotropic") {
    phase_kind_ = PhaseKind::Isotropic;
  }
}

Vec3 PhotonTracer::scatter(const Vec3& d, Sampler& s) const {
  double cos_t, sin_t;
  if (phase_kind_ == PhaseKind::HG) {
    // core/physics/phase_hg.cpp's inversion, with its constants precomputed.
    const double sq = hg_a_ / (hg_b_ + hg_c_ * s.next());
    cos_t = std::clamp((hg_d_ - sq * sq) * hg_e_, -1.0, 1.0);
    sin_t = std::sqrt(std::max(0.0, (1 - cos_t) * (1 + cos_t)));
  } else if (phase_kind_ == PhaseKind::Isotropic) {
    cos_t = std::clamp(1.0 - 2.0 * s.next(), -1.0, 1.0);
    sin_t = std::sqrt(std::max(0.0, (1 - cos_t) * (1 + cos_t)));
  } else {
    // From theta itself: sin(theta) stays accurate for the tiny angles of B = 1e-8.
    const double theta = scene_.phase->sample_theta(s);
    cos_t = std::cos(theta);
    sin_t = std::sin(theta);
  }
  // Azimuth without sin/cos: a uniform point (x, y) in the unit disc (by
  // rejection from the square, 32-bit coordinates, 4/pi tries on average) has
  // phi uniform, and (cos phi, sin phi) = (x^2 - y^2, 2 x y) / (x^2 + y^2)
  // (the angle doubled, still uniform).
  double x, y, q;
  do {
    x = static_cast<double>(s.next_u32()) * 0x1.0p-31 - 1.0;
    y = static_cast<double>(s.next_u32()) * 0x1.0p-31 - 1.0;
    q = x * x + y * y;
  } while (!(q < 1.0 && q > 0.0));
  const double f = sin_t * (1.0 / q);  // 1/q does not wait for the polar angle
  const Frame fr(d);
  Vec3 n = fr.u * ((x * x - y * y) * f) + fr.v * (2.0 * x * y * f) + fr.w * cos_t;
  // The frame is orthonormal to rounding: one Newton step for 1/|n| (no sqrt,
  // no division) keeps |n| = 1 to rounding over any number of scatterings.
  return n * (0.5 * (3.0 - dot(n, n)));
}

double PhotonTracer::flight(double h0, double mu, double col) const {
  const DensityProfile& dp = density_;
  if (dp.kind == DensityProfile::Kind::Constant && dp.rho0 > 0 && h0 >= dp.h_min && h0 <= dp.h_max) {
    // Inside a constant slab (or unbounded medium) the answer is col / rho0,
    // unless the flight reaches the face first: then the photon escapes.
    const double t = col * inv_rho0_;
    const double face = mu > 0 ? (dp.h_max - h0) / mu : (mu < 0 ? (dp.h_min - h0) / mu : kInf);
    return t <= face ? t : kInf;
  }
  return dp.invert_column(h0, mu, col);
}

// The steps of trace() are inline (declared private in transport.h, used only
// here) so that the walk compiles as one loop, as it did before the split:
// out of line, the weight would go through memory at every collision.
namespace {
constexpr uint64_t kPollEvery = 4096;  // collisions between polls of the interrupt flag and the clock (~50 us)
}  // namespace

inline bool PhotonTracer::clip_to_world(const Vec3& p, const Vec3& d, double& t) const {
  if (!(world_r2_ > 0)) return false;
  // Distance to the world sphere from inside, in the form without cancellation.
  const double b = dot(p, d), c = std::min(0.0, dot(p, p) - world_r2_), q = std::sqrt(b * b - c);
  const double t_exit = b > 0 ? -c / (b + q) : q - b;
  if (t <= t_exit) return false;
  t = t_exit;
  return true;
}

inline void PhotonTracer::score_flight(int k, const Vec3& p, const Vec3& d, double t, double w, double path,
                                size_t& next_cos, BatchTally& tally) const {
  // Only what the requested tallies read: no scoring at all of a direct
  // piece when neither direct nor moments are asked for.
  const bool fluence = k == 0 ? tallies_.direct : tallies_.psi || tallies_.orders;
  if (fluence || tallies_.moments)
    score_piece(grid_, p, d, t, w, fluence ? tally.fluence_of(k) : nullptr,
                tallies_.moments ? tally.m0_of(k) : nullptr, tally.m2_of(k),
                k > 0 ? tally.m0_in.data() : nullptr, tally.m2_in.data(), tally.scratch);
  const size_t n_cos = cosine_at_.size();
  while (next_cos < n_cos && cosine_at_[next_cos] < path + t) {
    if (cosine_at_[next_cos] >= path) {
      tally.cos_w[next_cos] += w;
      tally.cos_wc[next_cos] += w * d.z;
    }
    ++next_cos;
  }
}

inline Total PhotonTracer::escape_total(double mu) const {
  // Leaves for good: a slab is convex and the flight is straight.
  if (mu > 0 && std::isfinite(density_.h_max)) return kEscapedZ1;
  if (mu < 0 && std::isfinite(density_.h_min)) return kEscapedZ0;
  return kEscapedElsewhere;
}

inline bool PhotonTracer::absorb(Sampler& s, double& w, double* totals) const {
  if (analog_) {
    if (s.next() >= albedo_) { totals[kAbsorbed] += w; return false; }
    return true;
  }
  totals[kAbsorbed] += w * (1 - albedo_);
  w *= albedo_;
  return w > 0;  // albedo 0: all of it was absorbed above
}

inline bool PhotonTracer::roulette(Sampler& s, const Vec3& p, double& w, double* totals) const {
  if (w < rr_weight_) {
    if (s.next() >= rr_survival_) { totals[kRouletteKilled] += w; return false; }
    const double w_new = w / rr_survival_;
    totals[kRouletteGained] += w_new - w;
    w = w_new;
  }
  const double r2 = p.x * p.x + p.y * p.y;
  if (!far_roulette_ || !(p.z < 0 || p.z > grid_.z_max || r2 > grid_.r_max2)) return true;
  const double oz = std::max({0.0, -p.z, p.z - grid_.z_max});
  const double orr = std::max(0.0, std::sqrt(r2) - grid_.r_max);
  const double out2 = oz * oz + orr * orr;
  if (!(out2 > margin2_)) return true;
  const double target = beam_.power() * std::exp((std::sqrt(out2) - margin_) * inv_far_length_);
  if (w < target) {
    if (s.next() * target >= w) { totals[kRouletteKilled] += w; return false; }
    totals[kRouletteGained] += target - w;
    w = target;
  }
  return true;
}

bool PhotonTracer::trace(uint64_t index, BatchTally& tally) const {
  Sampler s(seed_, index, 0);
  Vec3 p(0, 0, 0), d(0, 0, 1);
  double w = beam_.power();
  if (!beam_.is_delta()) {
    const EmissionSample e = beam_.sample_emission(s);
    d = normalize(beam_.frame().to_local(e.w));
    w = e.weight;
  }
  // This photon's totals, added to the batch once at the end (compensated).
  struct Flush {
    BatchTally& t;
    double v[kNumTotals] = {};
    ~Flush() { t.add_totals(v); }
  } flush{tally};
  double* totals = flush.v;
  totals[kLaunched] += w;
  uint64_t order = 0;
  double path = 0;  // path length travelled so far, length
  size_t next_cos = 0;
  uint64_t next_check = std::min(kPollEvery, max_collisions_);  // collision count of the next poll or the cap
  for (;;) {
    const int k = static_cast<int>(std::min<uint64_t>(order, kOrders - 1));
    const double mu = dot(d, axis_local_);
    const double h0 = h_offset_ + dot(p, axis_local_);
    // Optical depth to the next collision; 1 - u is exact for u = k 2^-53, so log needs no log1p.
    const double tau = -std::log(1.0 - s.next());
    double t = flight(h0, mu, tau * inv_sigma_t_);
    const bool left_world = clip_to_world(p, d, t);
    score_flight(k, p, d, t, w, path, next_cos, tally);
    if (left_world) { totals[kEscapedElsewhere] += w; return true; }
    if (!std::isfinite(t)) { totals[escape_total(mu)] += w; return true; }
    path += t;
    p += d * t;
    totals[kCollisions] += 1;
    if (!absorb(s, w, totals)) return true;
    if (max_order_ > 0 && order >= max_order_) { totals[kKilledMaxOrder] += w; return true; }
    if (order + 1 >= next_check) {  // order + 1 = collisions so far
      if (order + 1 >= max_collisions_) {
        totals[kWalkCapped] += w;
        totals[kWalkCappedPhotons] += 1;
        return true;
      }
      if (interrupted() || (deadline_ > 0 && now_seconds() >= deadline_)) return false;
      next_check = std::min(next_check + kPollEvery, max_collisions_);
    }
    if (!roulette(s, p, w, totals)) return true;
    d = scatter(d, s);
    ++order;
  }
}

}  // namespace bs::pc
