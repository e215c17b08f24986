#include "methods.h"

#include <fmt/format.h>

#include <optional>
#include <stdexcept>

#include "core/util/error.h"
#include "core/scene/json_fields.h"
#include "core/method_description.h"
#include "external_method.h"
#include "vocabulary.h"

#if defined(BS_HAVE_PATHTRACER) && __has_include("pathtracer/pathtracer_description.h")
#include "pathtracer/pathtracer_description.h"
#define BS_CMP_PATHTRACER 1
#endif
#if defined(BS_HAVE_PHOTON_COUNT) && __has_include("photon_count/photon_count_description.h")
#include "photon_count/photon_count_description.h"
#define BS_CMP_PHOTON_COUNT 1
#endif
#if defined(BS_HAVE_NARROWBEAM) && __has_include("narrowbeam/narrowbeam_description.h")
#include "narrowbeam/narrowbeam_description.h"
#define BS_CMP_NARROWBEAM 1
#endif

namespace bs::cmp {

void MethodRegistry::add(MethodEntry e) {
  auto k = std::make_pair(e.kind, e.name);
  entries_[std::move(k)] = std::move(e);
}

const MethodEntry* MethodRegistry::find(OutputKind kind, const std::string& name) const {
  const auto it = entries_.find({kind, name});
  return it == entries_.end() ? nullptr : &it->second;
}

const MethodEntry& MethodRegistry::get(OutputKind kind, const std::string& name) const {
  if (const MethodEntry* e = find(kind, name)) return *e;
  std::string known;
  for (const auto& n : names(kind)) known += (known.empty() ? "" : ", ") + n;
  throw InputError(fmt::format("method '{}' does not exist for kind '{}' in this build (available: {})", name, to_string(kind),
                               known.empty() ? "none" : known));
}

std::shared_ptr<const Method> MethodRegistry::instance(OutputKind kind, const std::string& name,
                                                       const nlohmann::json& options) const {
  const MethodEntry& e = get(kind, name);
  const bool defaults = options.is_null() || options.empty();
  if (!defaults && !e.make_with) throw InputError(fmt::format("method '{}' takes no options", name));
  std::lock_guard<std::mutex> lock(mu_);
  std::string key = std::string(to_string(kind)) + "/" + name;
  if (!defaults) {
    key += '/';
    key += options.dump();
  }
  auto& slot = instances_[key];
  if (!slot) slot = defaults ? e.make() : e.make_with(options);
  return slot;
}

std::vector<std::string> MethodRegistry::names(OutputKind kind) const {
  std::vector<std::string> out;
  for (const auto& [k, e] : entries_)
    if (e.kind == kind) out.push_back(e.name);
  return out;
}

std::string value_channel(OutputKind kind) { return kind == OutputKind::Psi ? "psi" : "medium"; }

namespace {

// One entry per kind the description declares: its budget, the blocks it
// never reads (out of the cache key) and its options.
[[maybe_unused]] void add_description(MethodRegistry& r, const MethodDescription& d) {
  for (const MethodKind& k : d.kinds) {
    const auto kind = output_kind_from(k.kind);
    if (!kind) throw std::logic_error(fmt::format("method {} describes an unknown kind '{}'", d.name, k.kind));
    r.add({*kind, d.name, k.budget_unit, k.budget_field, k.default_budget, k.ignored_scene_blocks,
           [make = k.make] { return make(nlohmann::json::object()); }, k.max_budget, d.options,
           d.options ? k.make : nullptr});
  }
}

void add_default_methods(MethodRegistry& r) {
#ifdef BS_CMP_PATHTRACER
  add_description(r, bs::pt::pathtracer_description());
#endif
#ifdef BS_CMP_PHOTON_COUNT
  add_description(r, bs::pc::photon_count_description());
#endif
#ifdef BS_CMP_NARROWBEAM
  for (const auto& d : bs::nb::narrowbeam_descriptions()) add_description(r, d);
#endif
  (void)r;
}

}  // namespace

std::unique_ptr<MethodRegistry> registry_for(const nlohmann::json& sweep, const std::string& source,
                                             const std::string& base_dir) {
  auto r = std::make_unique<MethodRegistry>();
  add_default_methods(*r);
  if (!sweep.is_object() || !sweep.contains("methods") || !sweep.at("methods").is_array()) return r;
  const auto& methods = sweep.at("methods");
  for (size_t i = 0; i < methods.size(); ++i) {
    const auto& m = methods[i];
    if (!m.is_object() || !m.contains("command")) continue;
    const Fields f(m, source, fmt::format("methods.{}", i));
    const ExternalSpec spec = parse_external(f, base_dir);
    if (!f.has("kinds") || !f.raw("kinds").is_array() || f.raw("kinds").empty())
      f.fail("kinds", "an outside method must list the kinds it produces: [\"image\"], [\"psi\"] or both");
    for (const auto& k : f.raw("kinds")) {
      const OutputKind kind = parse_kind(f, "kinds", k);
      if (r->find(kind, spec.name))  // a built-in method, or this one listed twice
        f.fail("name", fmt::format("'{}' already names a {} method", spec.name, to_string(kind)));
      // Like the built-in methods: a camera change does not recompute Psi, nor a grid change an image.
      r->add({kind, spec.name, spec.budget_unit, "", 0, {kind == OutputKind::Psi ? "camera" : "psi"},
              [spec, kind] { return make_external_method(spec, kind); }, 0, nullptr, nullptr});
    }
  }
  return r;
}

const MethodRegistry& default_registry() {
  static const MethodRegistry* r = [] {
    auto* p = new MethodRegistry;  // lives for the whole process
    add_default_methods(*p);
    return p;
  }();
  return *r;
}

}  // namespace bs::cmp
