#pragma once
// The path tracer as a bs::Method (core/estimator.h): the ground truth for
// images. Channels: total, medium, surface, single, multiple, each with
// ".var" (variance of the mean over independent passes), plus the exact
// accumulator state "pt.state.*" used by --resume (film.h).
//
// RunSettings: samples = passes (paths per pixel; default 64 when neither it
// nor time_limit is given), time_limit = seconds (stops after the pass that
// crosses it), resume = a previous output of the same scene, seed and options.
// The result for n passes is a pure function of (scene, options, seed, n):
// bit-identical for any thread count and for any interruption / resume.
#include <memory>

#include "core/estimator.h"
#include "pathtracer/options.h"

namespace bs::pt {

// Version of the estimator's numbers (part of compare's cache keys).
// pt-3: the joins' subpaths shared per pass (join_pool.h), light guiding.
// pt-4: light tracing from the same pool (n_L = its size), join_subpaths per
// camera vertex, roulette on connections that face away (join_thinning.h),
// light guiding only where it pays (guide_train.cpp): other numbers for the
// same seed, so compare's cached pt-3 results are not reused.
// pt-5: the Gaussian phase evaluated without acos (gaussian_phase_fast.h),
// other rounding; joins also thinned by their distance (join_range 2,
// join_thinning.h): other numbers for the same seed.
// pt-6: the joins' roulette drops groups of a subpath's vertices by one draw
// on a bound over a sphere holding them (join_thinning.h group_bound; each
// vertex kept with the same probability as before): other random numbers
// for the same seed.
inline constexpr const char* kPathTracerVersion = "pt-6";

std::unique_ptr<Method> make_pathtracer_method(const PathTracerOptions& options = {});

}  // namespace bs::pt
