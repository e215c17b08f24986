#include "pathtracer/pathtracer_description.h"

#include "pathtracer/options_json.h"
#include "pathtracer/pathtracer_method.h"

namespace bs::pt {

MethodDescription pathtracer_description() {
  auto make = [](const nlohmann::json& options) {
    const PathTracerOptions o = options_from_json(Fields(options, "pathtracer", "options"));
    return std::shared_ptr<const Method>(make_pathtracer_method(o));
  };
  // 10^7 spp: pathtracer --spp refuses more.
  const MethodKind image{"image", "spp", "", 64, 10000000, {"psi", "narrowbeam"}, make};
  return {"pathtracer", {image}, [](const Fields& f) { return options_record(options_from_json(f)); }};
}

}  // namespace bs::pt
