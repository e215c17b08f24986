#pragma once
// A sweep file (docs/sweep-format.md) and its expansion into configurations.
// A configuration is the base scene with the sweep's "set" overrides and one
// value of every axis applied, in that order, through core's apply_override
// (so setting medium.sigma_s keeps sigma_a fixed, medium.albedo keeps sigma_t).
// Every configuration's scene is parsed and validated here, before any work.
#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/scene/scene.h"
#include "methods.h"
#include "vocabulary.h"

namespace bs::cmp {

struct Axis {
  std::vector<std::string> fields;          // one field, or several varied together
  std::vector<std::vector<nlohmann::json>> values;  // values[k][f]: value k of field f
};

struct MethodSpec {
  std::string name;    // names its rows and output files
  std::string method;  // the registry's method it runs ("method", default: name)
  std::vector<OutputKind> kinds;                        // resolved against the registry
  std::map<OutputKind, std::vector<uint64_t>> budgets;  // per kind; never empty after parsing
  nlohmann::json outside;  // an outside method's settings (external_method.h), working_dir absolute; else null
  // Its "options", as the method's description records them (the values
  // other than the defaults; {} for none); null when the entry gives none.
  nlohmann::json options;
};

inline constexpr long long kMaxChunks = 100000;  // chunks of one reference
inline constexpr size_t kMaxInlineSceneBytes = size_t{64} << 20;  // as a scene file (core/scene/scene.cpp)

struct ReferenceSpec {
  std::string method;    // "pathtracer" (image), "photon_count" (psi)
  uint64_t budget = 0;   // spp or photons; with target_noise: the pilot run's budget
  uint64_t seed = 1;
  // Target noise floor (relative, docs/compare-output.md): a pilot run at
  // `budget` measures the noise floor nf0, and the reference is run at
  // k * budget, k = ceil(1.1 nf0^2 / target^2) (noise falls as
  // 1/sqrt(budget); 10% over for the pilot's own noise), at most max_budget.
  // 0 = a fixed budget.
  double target_noise = 0;
  uint64_t max_budget = 0;
  // A reference in chunks (reference_chunks.h): `chunks` runs of `budget`
  // each, or with target_noise as many as the merged noise floor needs, at
  // most max_chunks (grown chunk by chunk while the floor stays above the
  // target). Chunk 0 is the single-run reference, so chunks = 1 is that.
  uint64_t chunks = 1;
  uint64_t max_chunks = 0;  // > 0: the chunked form of target_noise
  bool chunked() const { return chunks > 1 || max_chunks > 0; }
};

struct MetricsSpec {
  // The Psi region leaves out the axis, where the 1/r spike is: bins whose
  // inner edge j dr is below psi_axis_radius (length units of the scene), so
  // that the region, and the ranking with it, does not move with nr.
  // psi_axis_bins >= 0 instead leaves out the first that many r bins (the
  // older rule; a plan written before the radius carries it).
  double psi_axis_radius = 0.1;
  int psi_axis_bins = -1;
  double floor_fraction = 1e-2; // eps_floor = floor_fraction * max |ref| over the region
  double above_noise_factor = 3;  // above_noise: rel_rms > factor * noise_floor (kept for old readers; no verdict uses it)
  double resolve_width = 0.05;    // resolved: half-width of error's 95% interval <= max(resolve_width,
  double resolve_fraction = 0.1;  //   resolve_fraction * error); absolute and relative parts
};

struct Sweep {
  std::string name, file, base_dir;
  // "product": every combination of the axes' values (the last axis fastest).
  // "one_at_a_time": the base scene, then each axis value alone on top of it
  // (every other field at the base scene's value): error against each
  // parameter around one working point, at the cost of a sum instead of a
  // product, and with no interplay of medium forms between axes.
  std::string design = "product";
  nlohmann::json base_scene;        // raw scene JSON (before overrides)
  std::string scene_source;         // file name or "<sweep>:scene"
  std::vector<std::string> set;     // overrides applied before the axes
  std::vector<Axis> axes;
  std::vector<OutputKind> kinds;
  std::vector<MethodSpec> methods;
  std::map<OutputKind, ReferenceSpec> reference;  // per kind
  uint64_t seed = 2;                // seed of every Monte Carlo method run (not the references')
  MetricsSpec metrics;
  nlohmann::json as_run;            // the sweep with every default filled in
};

struct Config {
  int index = 0;
  std::string id;                   // "c03-1a2b3c4d": index and a hash of the effective scene
  nlohmann::json params;            // {"medium.albedo": 0.8, ...}
  std::vector<std::string> overrides;  // set + axis assignments, in order
  Scene scene;                      // parsed and validated
};

// Throws InputError ("file: field: problem") for anything wrong, including a
// method the registry lacks and a Monte Carlo method run sharing its
// reference's seed (its error would not be independent of the reference).
Sweep parse_sweep(const nlohmann::json& j, const std::string& file, const std::string& base_dir,
                  const MethodRegistry& reg);
Sweep load_sweep(const std::string& path, const MethodRegistry& reg);

// The "metrics" block as a sweep, a plan's as_run and a score record it (the
// Psi axis rule in the form in use: psi_axis_radius or psi_axis_bins).
nlohmann::json metrics_spec_json(const MetricsSpec& m);
std::vector<Config> expand(const Sweep& s);

}  // namespace bs::cmp
