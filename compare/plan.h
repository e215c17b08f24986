#pragma once
// A sweep as a plan of independent jobs. A job is one run of one method (a
// reference or a method under test) on one effective scene with one budget
// and seed; its result is one file in the cache, named by its key. Jobs never
// depend on each other, so any executor may run them in any order, on any
// machine that sees the cache. Rows say which two job results one line of the
// results table compares; collecting reads only the cache.
//
// Cache key = hash of {format, kind, method, Method::version(), budget, the
// RunSettings samples, seed (Monte Carlo methods only), the method's options
// record when it has options other than its defaults, the effective scene
// without "name", "description" and the blocks the method never reads, and
// the content hash of every OBJ file the scene names}. The repository's git
// version is deliberately not in it: it changes with every unrelated commit
// and would throw away hours of references; Method::version() is the
// estimator's own code version and `compare regress` (which always runs cold)
// catches a change that forgot to bump it.
#include <cstdint>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "methods.h"
#include "sweep.h"
#include "vocabulary.h"

namespace bs::cmp {

inline constexpr int kCacheFormat = 1;

struct Job {
  std::string key;
  JobRole role = JobRole::Method;
  OutputKind kind = OutputKind::Image;
  std::string method;
  std::string method_version;
  std::string budget_unit;
  uint64_t budget = 0;      // what the results row reports
  uint64_t samples = 0;     // RunSettings::samples (0 when the budget is a scene field)
  uint64_t seed = 0;
  bool deterministic = false;
  nlohmann::json scene;     // effective scene of the run (budget field applied)
  std::string base_dir;     // relative paths in the scene resolve against it
  std::vector<std::string> configs;  // configuration ids that use this job
  int64_t chunk = -1;       // a reference's chunk index (reference_chunks.h), for labels; not in the key
  // The method's options record (a sweep entry's "options", core/method_description.h):
  // null for the defaults; in the key when given.
  nlohmann::json options;
  std::string label() const;          // "reference psi photon_count photons=200000 seed=1"
};

struct Row {
  std::string config_id;
  nlohmann::json params;
  OutputKind kind = OutputKind::Image;
  std::string method, budget_unit;
  uint64_t budget = 0, seed = 0;
  std::string job_key, ref_key;
  // Every chunk of the reference (reference_chunks.h), ref_key first; one
  // entry for a reference of one run.
  std::vector<std::string> ref_keys;
  std::string reference;    // "pathtracer spp=4096 seed=1", "pathtracer 8 chunks of spp=64 seed=1+"
  std::vector<std::string> reference_keys() const;  // ref_keys, or {ref_key} (an older plan)
};
// What a results row says of its Row (collect.h): config_id, params, kind,
// method, budget, budget_unit and reference, from the plan file's table of Row
// (the keys and the seed left out).
nlohmann::json row_columns_json(const Row& r);

struct PlannedConfig {
  std::string id;
  int index = 0;
  nlohmann::json params, scene;  // scene: effective, as the configuration's scene.json
  std::string base_dir;
};

// What planning may know of runs already made, asked for target-noise
// references: the executor's side answers from the cache
// (reference_target.h); planning itself never opens the cache.
class ReferenceProbe {
 public:
  virtual ~ReferenceProbe() = default;
  // A one-run reference's budget reaching r.target_noise, from its pilot's
  // result; 0 while the pilot has not run.
  virtual uint64_t target_budget(const ReferenceSpec& r, const Job& pilot, const MetricsSpec& m) const = 0;
  // A chunked reference's chunk count (reference_target.h says the rule); 0
  // while chunk 0 has not run. present: how many chunks 0..n-1 have run.
  virtual uint64_t target_chunks(uint64_t& present, const ReferenceSpec& r, const std::function<Job(uint64_t)>& chunk,
                                 const MetricsSpec& m) const = 0;
};

// One configuration's reference of one kind, as the rows use it: the cache
// keys of its chunks. Listed even for a sweep without methods (references
// only), so collect can write every reference.
struct PlannedReference {
  std::string config_id;
  OutputKind kind = OutputKind::Image;
  std::string label;
  std::vector<std::string> keys;
};

struct Plan {
  nlohmann::json sweep;     // the sweep as run
  // References with a target noise whose pilot run is not in the cache yet:
  // their rows are left out until the pilot has run and the plan is made
  // again (compare run does both; other executors run plan -> jobs twice).
  size_t pending_references = 0;
  MetricsSpec metrics;
  std::vector<PlannedConfig> configs;
  std::vector<Job> jobs;    // unique keys, in sweep order (references first within a configuration)
  std::vector<Row> rows;
  std::vector<PlannedReference> references;  // settled references (pending ones are not listed)
  std::map<std::string, size_t> job_index;  // key -> position in jobs
  const Job& job(const std::string& key) const;  // throws std::out_of_range
};

// Pure: the same arguments give the same plan. probe (may be null: every
// target-noise reference waits for its pilot) answers what has run.
Plan make_plan(const Sweep& s, const std::vector<Config>& configs, const MethodRegistry& reg,
               const ReferenceProbe* probe = nullptr);
nlohmann::json plan_to_json(const Plan& p);
Plan plan_from_json(const nlohmann::json& j, const std::string& source);  // throws InputError
nlohmann::json job_to_json(const Job& j);

// The key a job's content gives (what make_plan computed): run-job checks a
// plan's key against it, so an edited plan cannot store a result under
// another job's key. scene: the job's scene as parsed (its OBJ files resolved).
std::string expected_key(const Job& job, const MethodRegistry& reg, const Scene& scene);
bool is_key(const std::string& k);          // 32 lowercase hex digits
bool is_config_id(const std::string& id);   // "c<index>-<8 hex digits>"
// Sweep, method and output names: [A-Za-z0-9_.+-], 1-64 characters, not "." or
// ".." (they name folders and files and appear in job scripts).
bool is_safe_name(const std::string& n);
Job job_from_json(const nlohmann::json& j);

}  // namespace bs::cmp
