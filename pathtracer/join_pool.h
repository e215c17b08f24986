#pragma once
// Technique X's light subpaths of one pass (path_mis.h, bidir_connect.cpp),
// traced before the pass's camera paths and shared by all of them: camera
// vertex x_i of the path in pixel p is joined to subpath index(b, p, i) of
// beam b, a fixed hash. Why shared: a light subpath that happens to head
// toward the camera is the rare, bright event of a side view of a forward
// scatterer; joined to every vertex of one camera path it lands in one pixel
// as a firefly, joined to one vertex each of many camera paths it is spread
// over many pixels. Every join stays an independent light sample for its
// camera path (the pass's subpaths are i.i.d. and independent of the camera
// paths), so each estimate and path_mis.h's densities are as with one
// subpath per camera path; only the noise of neighbouring pixels correlates,
// as light tracing's already does.
#include <cstdint>
#include <vector>

#include "core/rng.h"
#include "pathtracer/light_subpath.h"

namespace bs::pt {

struct JoinPool {
  size_t per_beam = 0;            // subpaths per beam
  std::vector<LightVertex> v;     // every subpath's vertices, subpath s from off[s]
  std::vector<double> above;      // LightSubpath::above, same offsets
  std::vector<uint32_t> off, n;   // per subpath (beam-major)
  std::vector<double> pc_C3;      // per subpath
  // Subpath q of beam b: v[1 .. n] (the first stored vertex is v[1]).
  SubpathRef get(size_t b, size_t q) const {
    const size_t s = b * per_beam + q;
    return {v.data() + off[s] - 1, above.data() + off[s] - 1, static_cast<int>(n[s]), pc_C3[s]};
  }
  // The subpath camera vertex i of the path in pixel p joins, for beam b.
  size_t index(size_t b, uint64_t p, int i) const { return hash_key(b, p, static_cast<uint64_t>(i)) % per_beam; }
};

}  // namespace bs::pt
