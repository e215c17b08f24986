#pragma once
// The accuracy regression suite: a small fixed sweep (scenes/regress.json)
// run cold (a private, emptied cache, so it measures this build and not old
// results) and held against baselines stored in the repository
// (tests/baselines/regress.json and the reference EXRs beside it, in
// tests/baselines/regress/).
//
// It fails when
//  * a method's rel_rms grew beyond what noise allows:
//      rel_rms > base + 3 sqrt(nf^2 + nf_base^2) + 3 sqrt(mn^2 + mn_base^2) + 1e-6
//    (nf: noise floor of the reference, mn: the method's own relative noise;
//    with the seeds fixed an unchanged build reproduces the numbers exactly);
//  * a reference drifted beyond its own standard error: per element
//    z = (new - base) / sqrt(var_new + var_base) with a Sidak-corrected
//    threshold (alpha = 1e-3 over all elements), and the sum over the region
//    (image pixels are independent: variance of the sum = sum of variances;
//    Psi bins share photons, so the bound (sum of standard errors)^2 is used);
//  * a row or reference of the baseline is missing or its configuration changed.
// An error that shrank is reported (not a failure) so that --update records it.
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "collect.h"
#include "executor.h"

namespace bs::cmp {

struct RegressOptions {
  std::string sweep;      // default: <source>/scenes/regress.json
  std::string baselines;  // default: <source>/tests/baselines/regress.json
  std::string out;        // output folder (its cache/ is emptied first)
  bool update = false;
  ExecOptions exec;
};

struct Finding {
  bool failure = false;
  std::string text;
};

struct DriftTest {
  double worst_z = 0, threshold = 0, sum_z = 0;
  size_t tested = 0;
  bool pass = true;
};
// Reference drift test of a new reference against the baseline one. The
// sum's standard error: Psi bins share photons, so their errors are taken
// as fully correlated (sum of se); image pixels as independent (root of the
// summed variances).
DriftTest drift_test(const Image& now, const Image& base, OutputKind kind);

std::vector<Finding> compare_with_baseline(const nlohmann::json& baseline, const std::string& baseline_dir,
                                           const nlohmann::json& table, const std::string& out_dir);
// Writes the baseline file and reference EXRs; returns the list of changes.
std::vector<std::string> write_baseline(const nlohmann::json& old_baseline, const std::string& path,
                                        const nlohmann::json& table, const std::string& out_dir,
                                        const std::string& sweep_file);

std::string default_regress_sweep();
std::string default_regress_baselines();

// Returns the exit code: 0 pass, 1 regression found.
int run_regress(const RegressOptions& opt, const MethodRegistry& reg, const std::string& command);

}  // namespace bs::cmp
