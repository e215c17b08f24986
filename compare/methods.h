#pragma once
// The registry of methods compare can run. Everything in compare sees only
// bs::Method through it; methods.cpp alone knows the concrete libraries, and
// tests build their own registry of fake methods with known answers.
//
// The built-in methods describe themselves (core/method_description.h);
// methods.cpp turns each description into one entry per kind.
// A method is registered per output kind: "image" (channel "medium", camera
// raster) or "psi" (channel "psi", nr x nz grid). The same name may exist for
// both kinds ("proposed" renders images and evaluates Psi).
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "compare/vocabulary.h"
#include "core/estimator.h"
#include "core/scene/json_fields.h"

namespace bs::cmp {

struct MethodEntry {
  OutputKind kind = OutputKind::Image;
  std::string name;         // as in sweep files and results rows
  std::string budget_unit;  // "spp" | "photons" | "steps" | "axis_samples"
  // Scene field the budget is written to (e.g. "narrowbeam.steps"), so the
  // job's scene says everything; "" = the budget goes to RunSettings::samples.
  std::string budget_field;
  uint64_t default_budget = 0;  // used when a sweep names no budget and budget_field is ""
  // Top-level scene blocks the method never reads; left out of its cache key,
  // so that e.g. a camera change does not recompute a Psi reference.
  std::vector<std::string> ignored_scene_blocks;
  std::function<std::shared_ptr<const Method>()> make;
  // The largest budget the method's own tool accepts (its CLI's limit, where
  // larger is a typo); 0 = no limit beyond the scene's checks of budget_field.
  uint64_t max_budget = 0;
  // A sweep entry's "options" read strictly into their record
  // (core/method_description.h MethodDescription::options); empty = the
  // method takes no options.
  std::function<nlohmann::json(const Fields&)> parse_options;
  // The method with an options record (what parse_options returned).
  std::function<std::shared_ptr<const Method>(const nlohmann::json&)> make_with;
};

class MethodRegistry {
 public:
  void add(MethodEntry e);
  const MethodEntry* find(OutputKind kind, const std::string& name) const;
  // Throws InputError naming the methods that exist for `kind`.
  const MethodEntry& get(OutputKind kind, const std::string& name) const;
  // One shared instance per entry and options record (Method::run is const
  // and thread-safe); options null or {} = the defaults (make()).
  std::shared_ptr<const Method> instance(OutputKind kind, const std::string& name,
                                         const nlohmann::json& options = nullptr) const;
  std::vector<std::string> names(OutputKind kind) const;

 private:
  std::map<std::pair<OutputKind, std::string>, MethodEntry> entries_;
  mutable std::map<std::string, std::shared_ptr<const Method>> instances_;
  mutable std::mutex mu_;
};

// The value channel each kind is scored on.
std::string value_channel(OutputKind kind);

// The real methods, for whichever libraries were linked into this build.
const MethodRegistry& default_registry();

// The real methods plus a sweep's outside methods: the entries of its
// "methods" that have a "command" (external_method.h), each registered for
// its "kinds" (required). `sweep` is a sweep file or the "sweep" of a plan;
// base_dir is the sweep file's folder. Throws InputError naming the field.
std::unique_ptr<MethodRegistry> registry_for(const nlohmann::json& sweep, const std::string& source,
                                             const std::string& base_dir);

}  // namespace bs::cmp
