#pragma once
// Technique L of path_mis.h: light subpaths from a beam (light_walk.h),
// scattered in the medium and connected to the camera at every vertex from
// the second scattering event on, each splat weighed by its whole-path
// balance-heuristic share against the camera paths and the joins.
//
// Why: in a dense, forward-scattering medium the multiply scattered light
// comes from the bright region near the source, which camera walks reach
// rarely; light subpaths start there.
#include <cstdint>
#include <vector>

#include "pathtracer/integrator.h"
#include "pathtracer/splat.h"

namespace bs::pt {

class LightTracer {
 public:
  // paths_per_pass: light subpaths per pass (the n_L the integrator was built
  // with); beam_index: the beam's index in a JoinPool (run_pool).
  LightTracer(const TracingContext& ctx, const Camera& cam, const BeamLine& line, const Integrator& camera_side,
              uint64_t paths_per_pass, size_t beam_index = 0);
  uint64_t chunks() const { return chunks_; }
  static constexpr uint64_t kChunk = 1024;
  // Appends the splats of chunk c of one pass (its own random stream).
  void run_chunk(uint64_t chunk, Sampler& s, std::vector<Splat>& out) const;
  // The same for the pass's join pool (join_pool.h): its subpaths of this
  // beam, the first paths_per_pass of them, connected instead of new ones
  // (s: the roulette's stream only).
  void run_pool(const struct JoinPool& pool, uint64_t chunk, Sampler& s, std::vector<Splat>& out) const;

 private:
  void trace(Sampler& s, LightSubpath& sub, std::vector<Splat>& out) const;
  void connect(const SubpathRef& sub, int j, Sampler& s, std::vector<Splat>& out) const;
  const TracingContext& ctx_;
  const Camera& cam_;
  const BeamLine& line_;
  const Integrator& camera_side_;
  uint64_t n_ = 0, chunks_ = 0;
  size_t beam_index_ = 0;
};

}  // namespace bs::pt
