#include "methods.h"

#include <fmt/format.h>

#include "core/error.h"

#if defined(BS_HAVE_PATHTRACER) && __has_include("pathtracer/pathtracer_method.h")
#include "pathtracer/pathtracer_method.h"
#define BS_CMP_PATHTRACER 1
#endif
#if defined(BS_HAVE_PHOTON_COUNT) && __has_include("photon_count/photon_count_method.h")
#include "photon_count/photon_count_method.h"
#define BS_CMP_PHOTON_COUNT 1
#endif
#if defined(BS_HAVE_NARROWBEAM) && __has_include("narrowbeam/psi/psi_model.h") && \
    __has_include("narrowbeam/render/renderer.h")
#include "narrowbeam/psi/psi_model.h"
#include "narrowbeam/render/renderer.h"
#define BS_CMP_NARROWBEAM 1
#endif

namespace bs::cmp {

void MethodRegistry::add(MethodEntry e) {
  const std::string k = e.kind + "/" + e.name;
  entries_[k] = std::move(e);
}

const MethodEntry* MethodRegistry::find(const std::string& kind, const std::string& name) const {
  const auto it = entries_.find(kind + "/" + name);
  return it == entries_.end() ? nullptr : &it->second;
}

const MethodEntry& MethodRegistry::get(const std::string& kind, const std::string& name) const {
  if (const MethodEntry* e = find(kind, name)) return *e;
  std::string known;
  for (const auto& n : names(kind)) known += (known.empty() ? "" : ", ") + n;
  throw InputError(fmt::format("method '{}' does not exist for kind '{}' in this build (available: {})", name, kind,
                               known.empty() ? "none" : known));
}

std::shared_ptr<const Method> MethodRegistry::instance(const std::string& kind, const std::string& name) const {
  const MethodEntry& e = get(kind, name);
  std::lock_guard<std::mutex> lock(mu_);
  auto& slot = instances_[kind + "/" + name];
  if (!slot) slot = e.make();
  return slot;
}

std::vector<std::string> MethodRegistry::names(const std::string& kind) const {
  std::vector<std::string> out;
  for (const auto& [k, e] : entries_)
    if (e.kind == kind) out.push_back(e.name);
  return out;
}

std::string value_channel(const std::string& kind) { return kind == "psi" ? "psi" : "medium"; }

namespace {

void add_default_methods(MethodRegistry& r) {
#ifdef BS_CMP_PATHTRACER
  r.add({"image", "pathtracer", "spp", "", 64, {"psi", "narrowbeam"},
         [] { return std::shared_ptr<const Method>(bs::pt::make_pathtracer_method()); }});
#endif
#ifdef BS_CMP_PHOTON_COUNT
  r.add({"psi", "photon_count", "photons", "", 1000000, {"camera", "narrowbeam"},
         [] { return std::shared_ptr<const Method>(bs::pc::make_photon_count_method()); }});
#endif
#ifdef BS_CMP_NARROWBEAM
  for (const char* m : {"single", "direct", "proposed"}) {
    const std::string name = m;
    r.add({"psi", name, "axis_samples", "narrowbeam.axis_samples", 0, {"camera"},
           [name] { return std::shared_ptr<const Method>(bs::nb::make_psi_method(name)); }});
    r.add({"image", name, "steps", "narrowbeam.steps", 0, {"psi"},
           [name] { return std::shared_ptr<const Method>(bs::nb::make_render_method(name)); }});
  }
#endif
  (void)r;
}

}  // namespace

const MethodRegistry& default_registry() {
  static const MethodRegistry* r = [] {
    auto* p = new MethodRegistry;  // lives for the whole process
    add_default_methods(*p);
    return p;
  }();
  return *r;
}

}  // namespace bs::cmp
