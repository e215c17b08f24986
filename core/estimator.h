#pragma once
// The one small interface every method implements, so that compare treats
// the ground truths and the approximations alike and a new method is one new
// file. Two kinds of output share the Image container:
//
//  * image methods (pathtracer, narrowbeam render ...): width x height of the
//    scene camera; channel "medium" is what the narrow-beam renderers compute
//    and what compare scores (radiance, W / (m^2 sr) per unit beam power).
//  * Psi methods (photon_count, narrowbeam psi ...): nr columns x nz rows of the
//    scene's PsiGrid, row i = z bin i, column j = r bin j; channel "psi" is the
//    scattered fluence averaged over the bin (W/m^2 for the beam's power).
//
// Channel conventions: a value channel X may have "X.var", the variance of
// its mean (from independent batches); a deterministic method writes none.
// Meta keys every output carries: scene, derived, seed, tool, method,
// code_version, wall_time_s, preprocess_s (0 if none), samples.
#include <cstdint>
#include <memory>
#include <string>

#include "core/util/image.h"
#include "core/scene/scene.h"

namespace bs {

struct RunSettings {
  uint64_t seed = 1;
  int threads = 0;          // 0 = all cores (the caller installs the ThreadLimit)
  bool quiet = false;       // no progress output
  uint64_t samples = 0;     // budget: spp, photons, or steps per ray; 0 = method default
  double time_limit = 0;    // seconds; 0 = none (path tracer's --time)
  const Image* resume = nullptr;  // a previous partial output to continue (if supported)
};

struct RunResult {
  Image out;                     // channels and meta as above
  double preprocess_seconds = 0;  // pre-process wall time, apart from the run
  double run_seconds = 0;         // wall time of the run itself
  uint64_t samples_done = 0;      // true sample count (after an interrupt: what was done)
  bool interrupted = false;
};

class Method {
 public:
  virtual ~Method() = default;
  virtual std::string name() const = 0;       // e.g. "pathtracer", "proposed"
  virtual bool produces_psi() const = 0;      // false: an image method
  virtual bool deterministic() const = 0;     // true: no .var channels, seed ignored
  // Version of the estimator's own code, part of compare's cache keys: bump it
  // whenever a change alters the numbers it produces.
  virtual std::string version() const = 0;
  // Throws InputError for a scene the method cannot handle, before any work.
  virtual RunResult run(const Scene& scene, const RunSettings& settings) const = 0;
};

}  // namespace bs
