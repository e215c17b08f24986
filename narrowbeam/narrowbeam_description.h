#pragma once
// The narrow-beam methods (single, direct, proposed) as compare sees them
// (core/method_description.h): each makes Psi (budget axis_samples, written
// to the scene's narrowbeam.axis_samples; never reads the camera) and
// images (budget steps, narrowbeam.steps; never reads the psi block). Their
// options are the scene's narrowbeam block, so they take none here.
// Header-only: narrowbeam's library globs its subfolders, not this one.
#include <string>
#include <vector>

#include "core/method_description.h"
#include "narrowbeam/psi/psi_model.h"
#include "narrowbeam/render/renderer.h"

namespace bs::nb {

inline std::vector<MethodDescription> narrowbeam_descriptions() {
  std::vector<MethodDescription> out;
  for (const char* m : {"single", "direct", "proposed"}) {
    const std::string name = m;
    auto psi = [name](const nlohmann::json&) { return std::shared_ptr<const Method>(make_psi_method(name)); };
    auto image = [name](const nlohmann::json&) { return std::shared_ptr<const Method>(make_render_method(name)); };
    out.push_back({name,
                   {{"psi", "axis_samples", "narrowbeam.axis_samples", 0, 0, {"camera"}, psi},
                    {"image", "steps", "narrowbeam.steps", 0, 0, {"psi"}, image}},
                   nullptr});
  }
  return out;
}

}  // namespace bs::nb
