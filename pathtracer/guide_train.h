#pragma once
// Training of the camera walk's guide (guide_field.h) from light subpaths of
// their own random streams (guide_train.cpp): a pure function of scene,
// options, seed and the path count. (options.h guide_camera_passes > 0:
// from camera paths instead, in pathtracer_method.cpp.)
#include <cstdint>
#include <vector>

#include "pathtracer/beam_line.h"
#include "pathtracer/guided_direction.h"

namespace bs::pt {

// The scattered vertices (y_j, j >= 2) of paths_per_beam light subpaths per
// beam, in a fixed order (beam, chunk, path, vertex).
std::vector<GuideSample> collect_guide_samples(const TracingContext& ctx, const std::vector<BeamLine>& lines,
                                               uint64_t seed, uint64_t paths_per_beam);
// Whether the light / camera walk is guided: its option On, or Auto where it
// pays (guide_train.cpp says where that was measured).
bool light_guiding_on(const PathTracerOptions& opt, const TracingContext& ctx);
bool camera_guiding_on(const PathTracerOptions& opt, const TracingContext& ctx);

GuideField train_guide(const TracingContext& ctx, const std::vector<BeamLine>& lines, uint64_t seed,
                       uint64_t paths_per_beam, const GuideFitOptions& fit);

// The light walk's guide, symmetrically: n_paths unguided camera walks (free
// flight, phase sampling, Russian roulette; from pixels in turn, stopping at
// surfaces) are an analog simulation of the camera's importance, so their
// vertices x_m (m >= 2: importance scattered at least once; the first is what
// light tracing connects to directly) weighted by beta / (sigma_t rho), with
// direction -d_m (d_m the walk's direction arriving at x_m), sample the
// directions in which light at x_m goes on to be seen.
std::vector<GuideSample> collect_importance_samples(const TracingContext& ctx, const Camera& cam, uint64_t seed,
                                                    uint64_t n_paths);

// The guides of one run: the fields and what the walks read. Not copyable:
// the walks' guides point into the fields.
struct Guides {
  GuideField camera_field, light_field;
  CameraGuide camera;  // field nullptr: the camera walk is not guided
  LightGuide light;    // field nullptr: the light walk is not guided
  Guides() = default;
  Guides(const Guides&) = delete;
  Guides& operator=(const Guides&) = delete;
};
// Trains the guides that options and scene call for (light_guiding_on,
// camera_guiding_on), guide_paths training paths per pixel (and beam) each.
void train_guides(const TracingContext& ctx, const std::vector<BeamLine>& lines, const Camera& cam, uint64_t seed,
                  size_t pixels, Guides& out);

}  // namespace bs::pt
