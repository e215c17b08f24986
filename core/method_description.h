#pragma once
// What a method says about itself, for a tool that runs many methods
// (compare): the output kinds it produces, the budget each takes, the scene
// blocks it never reads (left out of its cache keys, so that a camera change
// does not recompute Psi) and the options it takes. Each library declares
// its methods' descriptions beside them (pathtracer/pathtracer_description.h,
// photon_count/photon_count_description.h, narrowbeam/narrowbeam_description.h);
// compare/methods.cpp only assembles them.
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/estimator.h"
#include "core/scene/json_fields.h"

namespace bs {

// One output kind of a method: "image" (channel "medium", camera raster) or
// "psi" (channel "psi", nr x nz grid), with its budget.
struct MethodKind {
  std::string kind;
  std::string budget_unit;   // "spp" | "photons" | "steps" | "axis_samples"
  // Scene field the budget is written to ("narrowbeam.steps"), so that the
  // job's scene says everything; "" = the budget is RunSettings::samples.
  std::string budget_field;
  uint64_t default_budget = 0;  // when a sweep names none and budget_field is ""
  uint64_t max_budget = 0;      // the largest the method's own tool accepts; 0 = the scene field's checks
  std::vector<std::string> ignored_scene_blocks;  // top-level blocks it never reads
  // The method for this kind with an options object (validated by
  // MethodDescription::options; {} = the defaults).
  std::function<std::shared_ptr<const Method>(const nlohmann::json& options)> make;
};

struct MethodDescription {
  std::string name;
  std::vector<MethodKind> kinds;
  // Reads a sweep's "options" for this method strictly (InputError naming the
  // field) and returns their record: the options that differ from the
  // defaults, as an options object make() accepts ({} for the defaults).
  // Empty = the method takes no options.
  std::function<nlohmann::json(const Fields&)> options;
};

}  // namespace bs
