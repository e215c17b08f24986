#pragma once
// Path-tracer options as JSON: a sweep's method "options" (docs/sweep-format.md).
// Keys are PathTracerOptions' field names (options.h says what each means):
//   booleans  distance_nee equiangular beam_profile beam_line light_tracing joins join_pool
//   integers  max_depth rr_depth rr_tail_depth line_splats light_paths guide_paths
//             guide_camera_passes join_pool_size join_subpaths join_candidates
//   numbers   narrow_B_l rr_tail guide_fraction join_thinning join_range
//   "on" | "off" | "auto"  guide_light guide_camera
// and "strategies" (set_strategies' spec, "dist+eq", "auto", ...), applied
// before the single fields, which then override it. Strict: an unknown key,
// a wrong type or a value out of range is an InputError naming the field.
// Not settable here: the checkpoint (a tool's output, not the estimator).
#include <nlohmann/json.hpp>

#include "core/scene/json_fields.h"
#include "pathtracer/options.h"

namespace bs::pt {

PathTracerOptions options_from_json(const Fields& f);

// Every option of the list above, under its key (strategies as the fields it sets).
nlohmann::json options_to_json(const PathTracerOptions& o);

// The options that differ from the defaults ({} for the defaults): what a
// run records, so that options equal to the defaults name the default run.
nlohmann::json options_record(const PathTracerOptions& o);

}  // namespace bs::pt
