#pragma once
// Options of the path tracer (the estimator's knobs, recorded in every output).
#include <functional>
#include <string>

#include "core/image.h"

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
  int line_splats = 1;       // light-traced samples per pixel, pass and beam splatted to the camera (splat.h)
  int light_paths = 1;       // light subpaths per pixel, pass and beam (strategy lt)
  double checkpoint_seconds = 0;                  // progressive output period, 0 = none
  std::function<void(const Image&)> checkpoint;  // called with the partial result
  std::string strategy_name() const;              // e.g. "dist+eq+bp+line"
};

// Parses "dist+eq+bp+line+lt+join" (any subset, for every beam), "auto" (all
// six, bp and line only for beams with B_l < 1e-3: the default), "full" (= all
// six for every beam) or "baseline" (= "dist").
// Throws InputError naming the option on an unknown strategy.
void set_strategies(PathTracerOptions& o, const std::string& spec);

}  // namespace bs::pt
