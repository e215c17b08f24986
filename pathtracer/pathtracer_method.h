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
inline constexpr const char* kPathTracerVersion = "pt-3";  // pt-3: shared join subpaths, light guiding

std::unique_ptr<Method> make_pathtracer_method(const PathTracerOptions& options = {});

}  // namespace bs::pt
