#pragma once
// The light subpaths of one pass for the joins (technique X of path_mis.h,
// bidir_connect.cpp) and for light tracing (technique L, light_tracer.h),
// traced before the pass's camera paths and shared by all of them: camera
// vertex x_i of the path in pixel p is joined to subpaths index(b, p, 16 i + m),
// m < options.h join_subpaths, of beam b (a fixed hash), each weighed 1/m;
// light tracing connects every subpath of the pool to the camera.
//
// Why shared: a light subpath that happens to head toward the camera is the
// rare, bright event of a side view of a forward scatterer; joined to every
// vertex of one camera path (pt-2) it lands in one pixel as a firefly, joined
// to one vertex each of many camera paths it is spread over many pixels.
// Every join stays an independent light sample for its camera path (the
// pass's subpaths are i.i.d. and independent of the camera paths), so each
// estimate and path_mis.h's densities are as with one subpath per camera
// path (n_L = the pool's size for light tracing); only the noise of pixels
// of the same pass correlates, as light tracing's always has (film.h keeps
// the image sum's own error for that). Light tracing reusing the subpaths
// saves their tracing; its estimates and the joins' are each unbiased, and
// the MIS weights still sum to one per path.
#include <cstdint>
#include <vector>

#include "core/util/rng.h"
#include "pathtracer/light_subpath.h"

namespace bs::pt {

struct JoinPool {
  size_t per_beam = 0;            // subpaths per beam
  std::vector<LightVertex> v;     // every subpath's vertices, subpath s from off[s]
  std::vector<double> above;      // LightSubpath::above, same offsets
  std::vector<uint32_t> off, n;   // per subpath (beam-major)
  std::vector<double> pc_C3;      // per subpath
  std::vector<float> hot;         // y and din of every vertex as floats, 6 each, same order (index 0 too)
  std::vector<float> bound;       // per group of kJoinGroup vertices of a subpath: a sphere holding their y (4 each)
  std::vector<uint32_t> boff;     // per subpath: the index of its first group in bound / 4
  // Subpath q of beam b: v[1 .. n] (the first stored vertex is v[1]).
  SubpathRef get(size_t b, size_t q) const {
    const size_t s = b * per_beam + q;
    return {v.data() + off[s] - 1, above.data() + off[s] - 1, static_cast<int>(n[s]), pc_C3[s], hot.data() + 6 * off[s],
            bound.data() + 4 * boff[s]};
  }
  // The subpath camera vertex i of the path in pixel p joins, for beam b.
  size_t index(size_t b, uint64_t p, int i) const { return hash_key(b, p, static_cast<uint64_t>(i)) % per_beam; }
};

// Fills pool.bound and pool.boff from pool.hot, off and n (SubpathRef::bound).
void build_group_spheres(JoinPool& pool);

}  // namespace bs::pt
