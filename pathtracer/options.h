#pragma once
// Options of the path tracer (the estimator's knobs, recorded in every output).
#include <functional>
#include <string>

#include "core/util/image.h"

namespace bs::pt {

struct PathTracerOptions {
  // Strategies that sample the last scattering vertex before the light; every
  // enabled one contributes, weighted by the balance heuristic over all of them.
  bool distance_nee = true;  // next-event estimation at free-flight vertices
  bool equiangular = true;   // equiangular points on each segment, per beam
  bool beam_profile = true;  // points drawn by the beam's angular profile, per beam
  bool beam_line = true;     // points drawn on the beam itself, connected to the path
  // Multiple scattering in the medium (path_mis.h), every beam:
  bool light_tracing = true; // lt: light subpaths connected to the camera (light_tracer.h)
  bool joins = true;         // join: light subpaths joined to camera paths (bidir_connect.cpp)
  // bp and line serve only beams with B_l below this (rad^2; 0 = every beam):
  // for wide beams dist + eq alone are cheaper for the same noise.
  double narrow_B_l = 1e-3;
  int max_depth = 1024;      // scattering events (medium or surface) per path; 1 = single scattering
  int rr_depth = 4;          // Russian roulette from this many events on
  // Russian roulette on the camera walk's tail: from this many events on its
  // survival probability is also multiplied by rr_tail (0 = off, pt-4). On
  // side views of forward scatterers the camera vertices past ~16 events make
  // under 2% of the image and its variance but ~40% of the camera walk's
  // vertices (each one joined and connected); roulette keeps them unbiased
  // (path_mis.h leaves roulette out of every density).
  int rr_tail_depth = 0;
  double rr_tail = 0.5;      // in (0, 1]
  int line_splats = 1;       // light-traced samples per pixel, pass and beam splatted to the camera (splat.h)
  int light_paths = 1;       // light subpaths per pixel, pass and beam (strategy lt)
  // Guiding (guide_train.h, guided_direction.h): a walk's directions drawn
  // from the one-sample mixture of the phase function and its product with a
  // learned directional field. Auto: on where it was measured to pay
  // (guide_train.cpp light_guiding_on / camera_guiding_on).
  enum class Guiding { Off, On, Auto };
  Guiding guide_light = Guiding::Auto;  // lguide: light subpaths toward the camera's importance
  Guiding guide_camera = Guiding::Off;  // cguide: camera paths toward the scattered radiance
  double guide_fraction = 0.5;  // the guide's share of a guided walk's directions, (0, 1)
  int guide_paths = 4;          // training paths per pixel (and beam) for each guide, once per run
  // The camera guide's training: 0 = from light subpaths (guide_train.h);
  // n > 0 = from n unguided passes of camera paths, each medium vertex's
  // sampled direction weighted by the radiance the path found along it
  // (Integrator::trace's record), the cells where camera vertices are.
  int guide_camera_passes = 0;
  // The light subpaths of joins and light tracing: one pool per pass shared
  // by all camera paths (join_pool.h), or (false: pt-2's estimator) one per
  // camera path from its stream for the joins and light_paths per pixel of
  // their own for light tracing.
  bool join_pool = true;
  int join_pool_size = 4096;    // pool subpaths per beam and pass (at most light_paths per pixel; fewer
                                // where 2^20 vertices would not hold them at their longest)
  int join_subpaths = 2;        // pool subpaths per beam each camera vertex is joined to, 1 .. 16
                                // (with resampled joins: vertices drawn per beam and camera vertex)
  // Resampled joins (join_resample.h): each camera vertex scans this many pool
  // subpaths per beam and joins join_subpaths of their vertices drawn by a
  // bound of their contribution; 0 = off (pt-4), 1 .. 16, -1 = auto (where it
  // pays, join_resample.h). With join_pool only.
  int join_candidates = -1;
  // Russian roulette on connections (joins, medium next-event estimation,
  // light tracing) whose scattering angles are far from the phase peak:
  // join_thinning.h's eps, in [0, 1); 0 = off (pt-2).
  double join_thinning = 0.01;
  // With join_thinning: joins also thinned by their distance (join_thinning.h
  // g(t)) beyond this many mean free paths 1/sigma_t; 0 = off (pt-4), >= 0.
  // 2: measured on paper_like and its variants (README, pt-5), 0.99-1.45x the
  // efficiency of off.
  double join_range = 2;
  double checkpoint_seconds = 0;                  // progressive output period, 0 = none
  std::function<void(const Image&)> checkpoint;  // called with the partial result
  std::string strategy_name() const;              // e.g. "dist+eq+bp+line"
};

// "on", "off", "auto" (Guiding); throws InputError naming `what` otherwise.
PathTracerOptions::Guiding parse_guiding(const std::string& s, const std::string& what);
const char* guiding_name(PathTracerOptions::Guiding g);

// Parses "dist+eq+bp+line+lt+join+lguide+cguide" (any subset, for every
// beam), "auto" (the six sampling strategies, bp and line only for beams with
// B_l < 1e-3, light guiding where it pays: the default), "full" (all eight
// for every beam) or "baseline" (= "dist").
// Throws InputError naming the option on an unknown strategy.
void set_strategies(PathTracerOptions& o, const std::string& spec);

}  // namespace bs::pt
