#pragma once
// `compare reference SCENE.json`: a reference EXR of one scene, made of
// chunks (reference_chunks.h) through the same plan, cache and executor as a
// sweep, for users who want only the reference. It is a sweep without
// methods: its chunks are ordinary cache entries, so a later run with a lower
// target adds chunks and recomputes nothing, and `compare plan` of the same
// sweep hands them to the Dask or Slurm executors.
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cache.h"
#include "executor.h"
#include "sweep.h"

namespace bs::cmp {

struct ReferenceOptions {
  std::string scene;               // scene file
  std::vector<std::string> set;    // field=value overrides
  std::string kind = "image";      // image | psi
  std::string method;              // default: pathtracer (image), photon_count (psi)
  uint64_t chunk_budget = 0;       // spp or photons per chunk
  uint64_t seed = 1;
  double target_noise = 0;         // > 0: chunks until the merged noise floor reaches it
  uint64_t chunks = 1;             // without target_noise: this many
  uint64_t max_chunks = 64;        // with target_noise: at most this many
  MetricsSpec metrics;             // the region the noise floor is measured over
  std::string out;                 // the merged EXR
};

// The sweep the reference is (as JSON: `compare plan` takes it too).
nlohmann::json reference_sweep(const ReferenceOptions& o);

// Runs the chunks the cache lacks, writes the merge to o.out and returns the
// process exit status (0, or 130 when interrupted, 1 when a chunk failed).
int make_reference(const ReferenceOptions& o, const Cache& cache, const ExecOptions& ex, const std::string& command);

}  // namespace bs::cmp
