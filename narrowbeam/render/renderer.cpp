#include "render/renderer.h"

#include <fmt/format.h>

#include "core/util/error.h"
#include "render/render_methods.h"

namespace bs::nb {

std::vector<std::string> render_method_names() { return {"single", "direct", "proposed"}; }

std::unique_ptr<Method> make_render_method(const std::string& method) {
  if (method == "single") return make_single_method();
  if (method == "direct") return make_direct_method();
  if (method == "proposed") return make_proposed_method();
  throw InputError(fmt::format("--method: unknown renderer '{}' (single, direct, proposed)", method));
}

}  // namespace bs::nb
