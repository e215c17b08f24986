#pragma once
// Running jobs. run_job is what `compare run-job` (and any distributed
// executor) calls for one job; run_jobs is the local default: every missing
// job of a plan, in-process, without oversubscribing the cores.
//
// Threads: by default jobs run one after another, each with every core
// (threads = ThreadLimit of the process), so each job's wall time is measured
// on an unloaded machine, which is what error-against-time rows need. With
// jobs = N > 1, N jobs run at once, each inside its own tbb::task_arena of
// threads / N workers (tbb's global limit is process-wide, arenas are not),
// which helps sweeps of many small jobs; their wall times then are those of a
// 1/N share of the machine.
//
// Interruption (SIGINT/SIGTERM through core/util/interrupt.h): running jobs stop
// at the method's next check and are not stored; no new job starts; every job
// already stored stays, so a rerun continues where this one stopped.
#include <string>
#include <vector>

#include "cache.h"
#include "methods.h"
#include "plan.h"

namespace bs::cmp {

enum class JobStatus { Cached, Ran, Interrupted, Failed };

struct JobOutcome {
  JobStatus status = JobStatus::Failed;
  std::string error;     // for Failed
  double seconds = 0;    // wall time spent in this call
};

// Runs one job into the cache unless a valid result is there (checked under
// the key's lock, so concurrent sweeps compute it once). Never throws for a
// method's failure: that is returned as Failed with its message.
// The job's parsed scene; throws InputError unless the job's key is of its
// format and is the key its content gives (plan.h expected_key).
Scene verify_job_key(const Job& job, const MethodRegistry& reg);

JobOutcome run_job(const Job& job, const MethodRegistry& reg, const Cache& cache, int threads, bool quiet);

struct ExecOptions {
  int threads = 0;   // total worker threads (0 = all cores)
  int jobs = 1;      // jobs at once
  bool quiet = false;
};

struct ExecReport {
  size_t total = 0, cached = 0, ran = 0, failed = 0, not_run = 0;
  bool interrupted = false;
  std::vector<std::string> failures;  // "label: message"
};

ExecReport run_jobs(const std::vector<Job>& jobs, const MethodRegistry& reg, const Cache& cache,
                    const ExecOptions& opt);

// The local default (`compare run`): plan, run what the cache lacks, and
// plan again while target-noise references wait for their pilot runs.
struct SweepRun {
  Plan plan;         // the final plan (rows complete unless interrupted or failed)
  ExecReport exec;   // summed over the waves; total = the final plan's jobs
};
SweepRun run_sweep(const Sweep& s, const MethodRegistry& reg, const Cache& cache, const ExecOptions& opt);
// The same with the sweep's configurations expanded and its first plan made
// (with a reference_target.h CacheProbe of this cache) by the caller, who
// validated them before any work: neither is made twice.
SweepRun run_sweep(const Sweep& s, const std::vector<Config>& configs, Plan first, const MethodRegistry& reg,
                   const Cache& cache, const ExecOptions& opt);

}  // namespace bs::cmp
