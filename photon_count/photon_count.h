#pragma once
// Photon counting: the Monte Carlo ground truth for Psi(z, r) (the paper's Fig. 3).
//
// Photons leave the scene's beam psi.beam (B_l = 0: a pencil beam along its
// axis), fly exact free paths through the scene's medium (layered rho, slab
// => escape, no refraction), scatter with the scene's phase function and are
// absorbed by weight (implicit capture) or by termination. Russian roulette
// keeps every estimate unbiased (weights are raised by 1/survival).
//
// Coordinates: the beam frame of core/physics/beam.h, origin at the beam's position,
// z along its axis, r = distance from the axis (length units).
//
// Tallies (all per photon of the beam's power, i.e. in W/... for power W):
//  * fluence on the PsiGrid, by the track-length estimator with exact
//    segment / annulus intersection: bin (i, j) is z in [i dz, (i+1) dz],
//    r in [j dr, (j+1) dr], and its value is
//        Psi_ij = (1/V_ij) E[ sum over path pieces inside the bin of w * length ],
//        V_ij = pi ((j+1)^2 - j^2) dr^2 dz,
//    the average of the fluence over the bin's volume (W/m^2 for the beam's
//    power), NOT a value at the bin centre. Split by the number of
//    scatterings k before the piece: k = 0 is the direct (unscattered) light,
//    then k = 1, 2, 3 and k >= 4; "psi" is the sum over k >= 1.
//  * plane crossings at the bin edges z_i = i dz, i = 0..nz, over the whole
//    plane (not only r < r_max): M0(z_i) = E[sum w * sign(d_z)], the net flux
//    (W), and M2(z_i) = E[sum w * sign(d_z) * r^2], so M2/M0 is the mean square
//    radius (length^2) of the flux. A piece from z_a to z_b crosses z_i when
//    z_a <= z_i < z_b (forward) or z_b < z_i <= z_a (backward): the beam's
//    own start at z = 0 counts as crossing plane 0.
//  * totals: launched, absorbed, escaped through each slab face (z0: low
//    layer coordinate, z1: high), escaped elsewhere (the medium thins out to
//    nothing, or the light left the world sphere), roulette kills and the weight roulette gave to survivors,
//    killed at the maximum order, ended at the walk cap. Per photon,
//        launched = absorbed + escaped_z0 + escaped_z1 + escaped_elsewhere
//                   + roulette_killed - roulette_gained + killed_max_order + walk_capped
//    holds to rounding (energy_balance() returns the residual).
//  * walk cap: a walk that reaches max_collisions collisions is ended there
//    and its weight tallied as walk_capped (and the walk in walk_capped_photons):
//    a bias, never hidden (the tool warns when it is not zero). It bounds the
//    work of one photon in stiff media (sigma_t = 1e9, albedo 1: ~1e18
//    collisions to diffuse out of a metre-sized grid).
// Standard errors come from independent batches of photons (fixed photon
// ranges, reduced in order), so every number is a pure function of
// (scene, settings, seed) and does not depend on the thread count.
#include <cstdint>
#include <string>
#include <vector>

#include "core/scene/scene.h"

namespace bs::pc {

enum class Absorption {
  Weight,  // implicit capture: w *= albedo at each collision (default)
  Analog,  // the photon ends at a collision with probability 1 - albedo
};

// Which tallies a run scores (the tool's --tally). The default is all of
// them; a tally left out costs nothing in the walk (no scoring of the pieces
// only it needs, no batch reduction) and is absent from the output: no
// channel, no meta or JSON entry, so that a reader asking for it gets an error
// (photon_output.h) instead of zeros. Leaving tallies out draws the same
// random numbers, so the tallies kept are bit for bit those of the full run.
// The totals (energy balance, walk cap) and the mean-cosine diagnostic cost a
// few additions per collision and are always on.
struct Tallies {
  bool psi = true;      // "psi": fluence of scattered light (orders >= 1), channel psi
  bool orders = true;   // "orders": the same split by order, channels order1, order2, order3, order4plus
  bool direct = true;   // "direct": fluence of unscattered light, channel direct
  bool moments = true;  // "moments": plane-crossing moments (meta/JSON "moments", FILE.csv), every order
  // The names in this fixed order, comma separated: "psi,orders,direct,moments" for all.
  std::string names() const;
  bool all() const { return psi && orders && direct && moments; }
  bool operator==(const Tallies& o) const {
    return psi == o.psi && orders == o.orders && direct == o.direct && moments == o.moments;
  }
  // From a comma-separated list of psi, orders, direct, moments, or "all";
  // throws InputError naming the bad entry (an empty list is one).
  static Tallies parse(const std::string& list);
};

struct PhotonCountSettings {
  Tallies tallies;             // what to score (default: everything)
  uint64_t photons = 1000000;  // budget (the cap when rel_error > 0)
  double rel_error = 0;        // > 0: stop once the median relative standard error
                               // of psi over the inner bins (j < ceil(nr/2), psi > 0) is <= rel_error
  uint64_t seed = 1;
  int threads = 0;             // > 0: limit TBB to this many workers during the run
  uint64_t batch_photons = 0;  // photons per batch; 0 = automatic (see batch_size())
  Absorption absorption = Absorption::Weight;
  double roulette_weight = 1e-3;   // play roulette below this fraction of the launch weight
  double roulette_survival = 0.1;  // survival probability of that roulette
  // Distance roulette (a weight window by distance): a photon colliding at
  // distance d beyond `roulette_margin` outside the grid's cylinder (length;
  // < 0 = automatic, max(z_max, r_max)) is brought by roulette to the target
  // weight W(d) = power * exp((d - margin) / far_length) whenever it carries
  // less (far_length in length; <= 0 = automatic: margin / 4 at albedo >= 0.999,
  // else infinite, i.e. W = power: beyond the margin absorption turns analog and
  // no weight exceeds the launch weight). A rising window makes the survival
  // fall off with the distance reached, and a photon that comes back carries
  // at most W(d_max), not a weight that grew with every collision out there.
  // Unbiased. Needed to end walks in an unbounded medium of albedo 1.
  bool far_roulette = true;
  double roulette_margin = -1;
  double far_length = -1;
  // > 0: the medium ends at the sphere of this radius (length) about the beam's
  // position; light leaving it escapes (counted in escaped_elsewhere). In an
  // unbounded medium of albedo 1 the fluence near the source owes a large share
  // to long excursions, whose returns any roulette turns into rare heavy
  // weights (unbiased, but converging slowly); a world sphere with
  // far_roulette = false is the well-conditioned alternative.
  double world_radius = 0;
  uint64_t max_order = 0;          // > 0: end photons after this many scatterings (counted, biased)
  std::vector<double> cosine_at;   // path lengths s (length) for the mean-cosine diagnostic
  // Walk cap: a photon is ended at its max_collisions-th collision (>= 1).
  // 1e6 collisions cost ~0.2 s of one core (170 ns each at sigma_t = 1e9);
  // a walk of albedo 1 through 300 mean free paths takes ~1e5.
  uint64_t max_collisions = 1000000;
  double time_limit = 0;           // seconds; 0 = none; checked between waves of batches and
                                   // every 4096 collisions inside a walk (the cut batches are dropped)
  bool quiet = true;               // no progress bar
};

// The exact state of the reduction after a prefix of whole batches: what an
// interrupted or finished run leaves for --resume. Photons [0, next_photon)
// are in it, in batches of batch_photons (the last one may be shorter if the
// run was finished); `values` holds every reducer's running sums in the fixed
// order of BatchReduction (reduction.h; its size depends on the grid, the
// tallies and cosine_at).
// Continuing from it gives bit for bit what one run over the same photons gives.
struct PhotonCountState {
  uint64_t next_photon = 0;
  uint64_t batch_photons = 0;
  std::vector<double> values;
};

// Per-bin mean and standard error (of the mean) of one tally.
struct Tally {
  std::vector<double> mean, se;
};

struct PhotonCountResult {
  PsiGrid grid;
  Tallies tallies;       // what was scored: the Tally fields of the others stay empty
  uint64_t photons = 0;  // photons in the estimate (after an interrupt: its whole batches; with resume: all runs)
  uint64_t batches = 0;
  bool interrupted = false;
  uint64_t max_collisions = 0;      // the walk cap of the run (settings.max_collisions)
  bool time_limit_reached = false;  // stopped by time_limit (the photons are the whole batches done by then)
  double seconds = 0;
  // Fluence grids, row-major nz x nr (index i * nr + j), W/m^2 for the beam's power.
  Tally psi;                 // scattered light, all orders >= 1
  Tally order[5];            // order[0] = direct, order[1..3], order[4] = 4 or more
  const Tally& direct() const { return order[0]; }
  // Plane crossings at z_i = i dz, i = 0..nz (nz + 1 entries).
  Tally M0;                  // scattered light (orders >= 1), W
  Tally M2;                  // scattered light, W length^2
  Tally r2;                  // M2 / M0 (length^2), se by the delta method from batch covariances
  // The same, counting only crossings at r < r_max: in diffuse regimes the
  // whole-plane M2 is dominated by the rare light far off the axis.
  Tally M0_in, M2_in, r2_in;
  Tally M0_order[5];         // the same split as the fluence (whole plane)
  Tally M2_order[5];
  // Totals per photon (W for the beam's power) with standard errors, in the
  // order of total_names(): launched, absorbed, escaped_z0, escaped_z1,
  // escaped_elsewhere, roulette_killed, roulette_gained, killed_max_order,
  // collisions (mean number of collisions per photon, not an energy),
  // walk_capped (W), walk_capped_photons (fraction of the photons capped).
  std::vector<double> totals_mean, totals_se;  // in the order of total_names()
  static const std::vector<std::string>& total_names();
  double total(const std::string& name) const;
  double total_se(const std::string& name) const;
  double energy_balance() const;  // launched - (absorbed + escaped + killed - gained)
  // Mean cosine with the beam axis of all photons alive at path length cosine_at[k].
  Tally mean_cosine;
  PhotonCountState state;  // for --resume: photons == state.next_photon
};

// Photons per batch for a given budget: ceil(photons / 64) clamped to
// [1, 65536] (16384 in --rel-error mode), independent of the thread count.
// In --rel-error mode the stop rule is checked after every 8th batch (in
// batch order), so where it stops does not depend on the thread count either.
uint64_t batch_size(const PhotonCountSettings& s);

// Throws InputError (before any work) for a scene or settings it cannot handle.
void validate(const Scene& scene, const PhotonCountSettings& s);

// Runs the photons; polls bs::interrupted() (also inside walks, every 4096
// collisions) and returns what was done: the
// whole batches before the first one the interrupt cut short (the photons of
// later or unfinished batches are dropped, so that the result is a state that
// --resume can continue exactly). With `resume`, starts from that state (photon
// resume->next_photon, its batch size); throws InputError if the state does not
// fit this scene and settings (size, batch size).
PhotonCountResult count_photons(const Scene& scene, const PhotonCountSettings& s,
                                const PhotonCountState* resume = nullptr);

}  // namespace bs::pc
