#pragma once
// compare's subcommands, one function each (compare/main.cpp only adds them
// and dispatches). Each adds its options to the app and returns what runs
// when it was given; its arguments live in the closure.
#include <CLI/CLI.hpp>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "compare/executor.h"
#include "compare/methods.h"
#include "compare/plan.h"
#include "compare/reference_target.h"
#include "core/cli.h"

namespace bs::cmp {

// What every run reports about itself (provenance in results.json).
struct Invocation {
  std::string command;  // argv joined
  std::string started;  // UTC, ISO 8601
};

// $BEAMSHAFT_CACHE, else out/cache.
std::string default_cache();

// The executor's options, shared by run, run-job and reference.
struct ExecFlags {
  std::string cache;  // default $BEAMSHAFT_CACHE, else out/cache
  int threads = 0, jobs = 1;
  bool quiet = false, allow_commands = false;
  ExecFlags();
  void add_to(CLI::App& c);
  ExecOptions exec() const { return {threads, jobs, quiet}; }
};

struct Command {
  CLI::App* app = nullptr;
  std::function<int(const Invocation&)> run;  // called when app was given
};

// Sweeps: compare run / plan / run-job / collect / status (sweep_commands.cpp).
Command add_run_command(CLI::App& app);
Command add_plan_command(CLI::App& app);
Command add_run_job_command(CLI::App& app);
Command add_collect_command(CLI::App& app);
Command add_status_command(CLI::App& app);
// Tools: compare regress / score / diff / reference (tool_commands.cpp).
Command add_regress_command(CLI::App& app);
Command add_score_command(CLI::App& app);
Command add_diff_command(CLI::App& app);
Command add_reference_command(CLI::App& app);

// Shared by the commands (common.cpp).
std::string shell_quote(const std::string& s);
nlohmann::json read_json(const std::string& path);
// The programs a sweep's outside methods run, one line each; refused unless
// allowed (a sweep file with commands is code: docs/sweep-format.md).
std::vector<std::string> outside_commands(const nlohmann::json& sweep_as_run, const std::string& only_method = "");
void require_allowed(const std::vector<std::string>& cmds, bool allowed, bool quiet, const std::string& source);
// A sweep file with the registry of its methods (the built-in ones and its
// outside methods).
struct LoadedSweep {
  std::unique_ptr<MethodRegistry> reg;
  Sweep sweep;
};
LoadedSweep load_sweep_and_methods(const std::string& path);
// The cache folder as planning sees it, created by nobody: a cache and a
// probe over it if the folder exists, else none (an empty cache would answer
// the same), so a run refused before any work leaves no folder behind.
class ExistingCache {
 public:
  explicit ExistingCache(const std::string& dir);
  ExistingCache(const ExistingCache&) = delete;  // the probe refers to the cache
  ExistingCache& operator=(const ExistingCache&) = delete;
  const Cache* cache() const { return cache_ ? &*cache_ : nullptr; }
  const ReferenceProbe* probe() const { return probe_ ? &*probe_ : nullptr; }

 private:
  std::optional<Cache> cache_;
  std::optional<CacheProbe> probe_;
};
// A plan file, or a sweep file planned now.
Plan load_plan_or_sweep(const std::string& path, const Cache& cache);
nlohmann::json provenance(const Invocation& inv, const std::string& cache, const std::string& sweep, int threads);

}  // namespace bs::cmp
