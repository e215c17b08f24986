#pragma once
// One photon's random walk, scored into a BatchTally. Everything happens in
// the beam frame (origin at the beam's position, z = its axis); the medium's
// layer coordinate is h = h_offset + dot(x_local, axis_local), which is the
// world h = dot(x_world, axis) of core/physics/density.h after the rigid change of frame.
//
// Photon `index` draws all its numbers from Sampler(seed, index, 0), so its
// walk does not depend on which thread runs it or when.
//
// Order of events at a collision: absorption (weight or analog), the order cap,
// weight roulette, distance roulette, then the new direction from the phase
// function. With max_order = K the tallies of orders <= K stay exact; only the
// light that would have scattered more than K times is ended (and counted).
// The walk cap (max_collisions) comes with the order cap and is tallied as
// walk_capped; every 4096 collisions the walk also polls the interrupt flag
// and the deadline, so one endless walk cannot hold a run past either.
#include <cstdint>
#include <memory>

#include "batch_tally.h"
#include "core/scene/scene.h"
#include "cyl_tally.h"
#include "photon_count.h"

namespace bs::pc {

class PhotonTracer {
 public:
  // deadline: now_seconds() value at which walks give up (0 = none).
  PhotonTracer(const Scene& scene, const PhotonCountSettings& s, double deadline = 0);
  // False if the walk was abandoned (interrupt or deadline): its batch is then incomplete.
  bool trace(uint64_t index, BatchTally& tally) const;
  const CylGrid& grid() const { return grid_; }

 private:
  Vec3 scatter(const Vec3& d, Sampler& s) const;
  // Distance to column density `col` (length) from layer coordinate h0 along
  // slope mu: core's invert_column, with the constant-density case inlined.
  double flight(double h0, double mu, double col) const;
  // The steps of trace(), in its order. Each returns false where the photon
  // ends (its weight tallied in the total that ends it); w is its weight (W).
  // Shortens the flight t to the world sphere; true if it leaves the world there.
  bool clip_to_world(const Vec3& p, const Vec3& d, double& t) const;
  // The flight p + d s, s in [0, t], of light scattered k times, into the
  // tallies asked for, and the mean-cosine diagnostic at the path lengths
  // (path travelled before it) it passes; next_cos is the next one.
  void score_flight(int k, const Vec3& p, const Vec3& d, double t, double w, double path, size_t& next_cos,
                    BatchTally& tally) const;
  // The total a flight along slope mu that never collides escapes into.
  Total escape_total(double mu) const;
  // Absorption at a collision: weight (w *= albedo) or analog.
  bool absorb(Sampler& s, double& w, double* totals) const;
  // Weight roulette, then distance roulette far outside the grid.
  bool roulette(Sampler& s, const Vec3& p, double& w, double* totals) const;

  const Scene& scene_;
  const BeamLight& beam_;
  const DensityProfile& density_;
  CylGrid grid_;
  uint64_t seed_;
  Vec3 axis_local_;       // density axis in the beam frame, unit
  double h_offset_;       // layer coordinate of the beam's position, length
  double sigma_t_, albedo_;
  double inv_sigma_t_, inv_rho0_;  // 1/sigma_t (length), 1/rho0 (constant density only)
  bool analog_;
  double rr_weight_, rr_survival_;    // weight roulette threshold (W) and survival
  bool far_roulette_;
  double margin_, margin2_, inv_far_length_;  // distance roulette: margin (length), its square, 1/far_length
  double world_r2_;                   // squared world radius (0 = none), length^2
  uint64_t max_order_;
  uint64_t max_collisions_;
  double deadline_;
  std::vector<double> cosine_at_;
  Tallies tallies_;  // what the pieces are scored into (the walk itself does not depend on it)
  // Henyey-Greenstein and isotropic are sampled in cos(theta) directly (the
  // formulas of core/physics/phase_hg.cpp and phase_isotropic.cpp), which avoids an
  // acos/cos round trip per collision; others go through sample_theta().
  enum class PhaseKind { Generic, HG, Isotropic } phase_kind_ = PhaseKind::Generic;
  double g_ = 0;
  double hg_a_ = 0, hg_b_ = 0, hg_c_ = 0, hg_d_ = 0, hg_e_ = 0;  // 1-g^2, 1-g, 2g, 1+g^2, 1/(2g)
};

}  // namespace bs::pc
