#pragma once
// Collecting: from a plan and the cache, the output folder of
// docs/compare-output.md (results.csv/json, every EXR compared, the scenes).
// Reads only the cache and never runs a method, so it works the same after a
// local run, a Dask run or a Slurm array.
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "cache.h"
#include "plan.h"

namespace bs::cmp {

struct CollectReport {
  size_t rows = 0;      // rows written
  size_t references = 0;  // references written (configs/<id>/<kind>_reference.exr)
  size_t removed_configs = 0;  // configuration folders of another sweep, removed
  size_t missing = 0;   // rows left out because a result is not in the cache
  std::string results_csv, results_json;
  nlohmann::json table;  // {"columns": [...], "rows": [...]}
};

// The columns of results.csv/json, in order (params are one object in JSON,
// "param:<field>" columns in CSV).
const std::vector<std::string>& result_columns();

// A reference from its chunks' cache keys (plan.h Row::reference_keys): the
// cached result for one key, the merge of all (reference_chunks.h) for more,
// with their run times and samples summed. nullopt if one is missing (its key
// in *missing).
std::optional<CachedResult> load_reference(const Plan& plan, const Cache& cache, const std::vector<std::string>& keys,
                                           std::string* missing = nullptr);

// Computes one results row (without writing anything).
nlohmann::json result_row(const Plan& plan, const Row& row, const CachedResult& x, const CachedResult& ref);

// partial = false: a missing result is an error (InputError naming the job).
CollectReport collect(const Plan& plan, const Cache& cache, const std::string& out_dir,
                      const nlohmann::json& provenance, bool partial);

std::string results_csv(const nlohmann::json& table);

}  // namespace bs::cmp
