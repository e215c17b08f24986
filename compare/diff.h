#pragma once
// `compare diff OUT_A OUT_B`: two output folders of compare (e.g. the same
// sweep run with two versions of a renderer) row by row. The accuracy
// regression a user runs between two versions of a method.
//
// Rows are matched by (params, kind, method, budget): the configuration's
// swept values, not its id, so that a default added between two versions
// (which changes the id's scene hash) still matches. For each matched row
// with both errors finite:
//   change = error_B - error_A
//   se     = sqrt(se_A^2 + se_B^2), se_X = (error_hi - error_lo) / (2 x 1.96)
//            (each run's own 95% interval, docs/compare-output.md)
//   z      = change / se
// A change is `significant` when |z| exceeds the two-sided Sidak threshold
// for a family-wise alpha over all the compared rows (default 0.05), so that
// a table of many rows does not flag one by chance; it `exceeds_noise` when
// |change| is larger than each run's own interval half-width (the plain
// reading: beyond both runs' noise). A row whose error has no upper bound
// (a reference that is mostly noise) is compared as undecided. The two
// errors are taken against each run's own reference: if the references
// differ (reference string), the row says so.
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace bs::cmp {

struct DiffRow {
  std::string key;           // "<kind> <method> <unit>=<budget> <params>"
  std::string kind, method;  // for the table
  nlohmann::json params, budget;
  bool in_a = false, in_b = false;
  double error_a = 0, error_b = 0, lo_a = 0, hi_a = 0, lo_b = 0, hi_b = 0;
  double change = 0, z = 0;
  double time_a = 0, time_b = 0;  // wall_time_s (NaN if missing)
  bool decided = false;           // both errors and intervals finite
  bool significant = false, exceeds_noise = false;
  bool same_reference = true;
};

struct DiffResult {
  std::vector<DiffRow> rows;
  size_t compared = 0;  // rows decided
  double alpha = 0.05, z_threshold = 0;
  size_t worse = 0, better = 0;  // significant changes each way
  std::vector<std::string> notes;  // sweeps differ, rows missing, ...
};

struct DiffOptions {
  double alpha = 0.05;  // family-wise, over the compared rows
};

// a, b: the results.json tables; sweep_a, sweep_b: the sweep.json files
// (null when absent), compared for a note only.
DiffResult diff_results(const nlohmann::json& a, const nlohmann::json& b, const nlohmann::json& sweep_a,
                        const nlohmann::json& sweep_b, const DiffOptions& o = {});

// Reads OUT/results.json (and OUT/sweep.json if present) of both folders.
DiffResult diff_folders(const std::string& out_a, const std::string& out_b, const DiffOptions& o = {});

nlohmann::json diff_json(const DiffResult& d, const std::string& a, const std::string& b);
std::string diff_text(const DiffResult& d, const std::string& a, const std::string& b);

}  // namespace bs::cmp
