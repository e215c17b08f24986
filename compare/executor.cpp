#include "executor.h"

#include <fmt/format.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <map>
#include <mutex>
#include <thread>

#include "core/util/error.h"
#include "core/util/interrupt.h"
#include "core/util/parallel.h"
#include "core/util/progress.h"
#include "reference_target.h"

namespace bs::cmp {

namespace {

void check_output(const Job& job, const Image& out) {
  const std::string ch = value_channel(job.kind);
  if (out.channel_index(ch) < 0) throw std::runtime_error(fmt::format("method output has no channel '{}'", ch));
  const auto [w, h] = expected_raster(job);
  if (out.width != w || out.height != h)
    throw std::runtime_error(fmt::format("method output is {}x{}, the scene asks for {}x{}", out.width, out.height, w, h));
  if (!job.deterministic && out.channel_index(ch + ".var") < 0)
    throw std::runtime_error(fmt::format("Monte Carlo method output has no channel '{}.var'", ch));
}

// A job whose first run took less than kFastJob is "fast": that run was a
// warm-up (page faults, thread pools, caches) and its time is the minimum of
// at least kMinRepeats repeats, until they time kTimedTotal or cost kMaxWall
// of wall time (an outside program pays its start-up per repeat though it
// reports only its render); at most kMaxRepeats and kHardWall. Slower jobs
// are timed by their one run: a warm-up is lost in their noise, and
// repeating them would multiply a sweep's cost.
constexpr double kFastJob = 0.2, kTimedTotal = 0.2, kMaxWall = 1.0, kHardWall = 10.0;
constexpr int kMinRepeats = 5, kMaxRepeats = 1000;

void time_repeats(const Method& method, const Scene& scene, const RunSettings& st, RunResult& r) {
  const auto note = r.out.meta.find("timing");  // a method's own account (outside methods)
  const std::string own = note == r.out.meta.end() ? "" : note->second + "; ";
  int n = 0;
  if (r.run_seconds + r.preprocess_seconds < kFastJob) {
    RunSettings q = st;
    q.quiet = true;
    double total = 0, best_run = 0, best_pre = 0, spent = 0;
    while (n < kMaxRepeats && spent < kHardWall && !(n >= kMinRepeats && (total >= kTimedTotal || spent >= kMaxWall)) &&
           !interrupted()) {
      const double t0 = now_seconds();
      const RunResult k = method.run(scene, q);
      const double wall = now_seconds() - t0;
      spent += wall;
      if (k.interrupted) break;
      const double run = k.run_seconds > 0 ? k.run_seconds : std::max(0.0, wall - k.preprocess_seconds);
      total += run + k.preprocess_seconds;
      ++n;
      if (n == 1 || run + k.preprocess_seconds < best_run + best_pre) {
        best_run = run;
        best_pre = k.preprocess_seconds;
      }
    }
    if (n > 0) {
      r.run_seconds = best_run;
      r.preprocess_seconds = best_pre;
    }
  }
  r.out.meta["timing_repeats"] = std::to_string(std::max(n, 1));
  r.out.meta["timing"] = own + (n > 0 ? fmt::format("min of {} after a warm-up", n) : "single run");
}

}  // namespace

Scene verify_job_key(const Job& job, const MethodRegistry& reg) {
  // A plan is a file from elsewhere: its key must be the one its content
  // gives, or an edited job would store under (or take the result of)
  // another job's key and poison the cache for every later run.
  if (!is_key(job.key)) throw InputError(fmt::format("job key '{}' is not 32 hex digits", job.key));
  const Scene scene = parse_scene(job.scene, "job " + job.key, job.base_dir);
  if (expected_key(job, reg, scene) != job.key)
    throw InputError(fmt::format("job {}: the key does not match the job's content (an edited plan, or one made "
                                 "by another version): make the plan again", job.key));
  return scene;
}

JobOutcome run_job(const Job& job, const MethodRegistry& reg, const Cache& cache, int threads, bool quiet) {
  JobOutcome o;
  const double t0 = now_seconds();
  try {
    const Scene scene = verify_job_key(job, reg);
    const Cache::Lock lock(cache, job.key);
    if (cache.has(job)) {
      o.status = JobStatus::Cached;
    } else {
      const auto method = reg.instance(job.kind, job.method, job.options);
      if (method->version() != job.method_version)
        throw InputError(fmt::format("the plan was made with {} version {}, this build has {}: make the plan again",
                                     job.method, job.method_version, method->version()));
      RunSettings st;
      st.seed = job.seed;
      st.threads = threads;
      st.quiet = quiet;
      st.samples = job.samples;
      const double r0 = now_seconds();
      RunResult r = method->run(scene, st);
      const double wall = now_seconds() - r0;
      if (!r.interrupted && !interrupted()) {
        check_output(job, r.out);
        if (!(r.run_seconds > 0)) r.run_seconds = std::max(0.0, wall - r.preprocess_seconds);
        time_repeats(*method, scene, st, r);
      }
      if (r.interrupted || interrupted()) {
        o.status = JobStatus::Interrupted;
      } else {
        if (r.samples_done == 0) r.samples_done = job.budget;
        cache.store(job, r);
        o.status = JobStatus::Ran;
      }
    }
  } catch (const std::exception& e) {
    o.status = JobStatus::Failed;
    o.error = e.what();
  }
  o.seconds = now_seconds() - t0;
  return o;
}

ExecReport run_jobs(const std::vector<Job>& jobs, const MethodRegistry& reg, const Cache& cache,
                    const ExecOptions& opt) {
  ExecReport rep;
  rep.total = jobs.size();
  std::vector<const Job*> todo;
  for (const Job& j : jobs) {
    if (cache.has(j)) ++rep.cached;
    else todo.push_back(&j);
  }
  if (!opt.quiet)
    fmt::print(stderr, "compare: {} jobs, {} already in the cache ({}), {} to run\n", rep.total, rep.cached,
               cache.dir(), todo.size());
  if (todo.empty()) return rep;
  const int total_threads = opt.threads > 0 ? opt.threads : ThreadLimit::hardware_threads();
  const int workers = std::max(1, std::min<int>({opt.jobs, static_cast<int>(todo.size()), total_threads}));
  const int share = std::max(1, total_threads / workers);
  std::atomic<size_t> next{0}, done{0};
  std::mutex mu;
  // ETA weighted by cost: a job's expected time is its budget times the
  // measured seconds per budget unit of its kind and method (a reference of
  // 1024 spp costs 16x the 64-spp row), refined as jobs finish; jobs without a
  // budget, or of a method not seen yet, count the mean time of their method,
  // else of every job so far.
  struct Rate {
    double seconds = 0, budget = 0, budgetless_seconds = 0;
    int jobs = 0, budgetless = 0;
  };
  std::map<std::string, Rate> seen;
  double seen_total = 0;
  std::vector<uint8_t> finished(todo.size(), 0);
  auto klass = [](const Job& j) { return std::string(to_string(j.kind)) + "/" + j.method; };
  auto expected = [&](const Job& j, double mean_all) {
    const auto it = seen.find(klass(j));
    if (it == seen.end()) return mean_all;
    const Rate& r = it->second;
    if (j.budget > 0 && r.budget > 0) return r.seconds / r.budget * static_cast<double>(j.budget);
    if (r.budgetless > 0) return r.budgetless_seconds / r.budgetless;
    return (r.seconds + r.budgetless_seconds) / r.jobs;
  };
  auto eta = [&] {
    const double mean_all = done > 0 ? seen_total / static_cast<double>(done) : 0.0;
    double t = 0;
    for (size_t k = 0; k < todo.size(); ++k)
      if (!finished[k]) t += expected(*todo[k], mean_all);
    return t / workers;
  };
  const double start = now_seconds();
  auto worker = [&] {
    tbb::task_arena arena(share);
    for (;;) {
      if (interrupted()) return;
      const size_t i = next++;
      if (i >= todo.size()) return;
      const Job& job = *todo[i];
      JobOutcome o;
      arena.execute([&] { o = run_job(job, reg, cache, share, opt.quiet || workers > 1); });
      std::lock_guard<std::mutex> lock(mu);
      const std::string where = job.configs.empty() ? "" : " for " + job.configs.front();
      switch (o.status) {
        case JobStatus::Ran: ++rep.ran; break;
        case JobStatus::Cached: ++rep.cached; break;  // another sweep computed it meanwhile
        case JobStatus::Interrupted: rep.interrupted = true; break;
        case JobStatus::Failed:
          ++rep.failed;
          rep.failures.push_back(fmt::format("{}{}: {}", job.label(), where, o.error));
          break;
      }
      if (o.status == JobStatus::Interrupted) continue;
      const size_t d = ++done;
      finished[i] = 1;
      if (o.status == JobStatus::Ran) {  // a cache hit says nothing of the cost
        Rate& sc = seen[klass(job)];
        ++sc.jobs;
        if (job.budget > 0) sc.seconds += o.seconds, sc.budget += static_cast<double>(job.budget);
        else sc.budgetless_seconds += o.seconds, ++sc.budgetless;
      }
      seen_total += o.seconds;
      if (!opt.quiet) {
        const double t = now_seconds() - start;
        const char* what = o.status == JobStatus::Ran ? "ran" : o.status == JobStatus::Cached ? "found" : "FAILED";
        fmt::print(stderr, "compare: [{}/{}] {} {}{} ({:.1f} s); elapsed {:.0f} s, ETA {:.0f} s\n", d, todo.size(),
                   what, job.label(), where, o.seconds, t, eta());
        if (o.status == JobStatus::Failed) fmt::print(stderr, "compare:   {}\n", o.error);
      }
    }
  };
  std::vector<std::thread> pool;
  for (int w = 1; w < workers; ++w) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  rep.interrupted = rep.interrupted || interrupted();
  rep.not_run = rep.total - rep.cached - rep.ran - rep.failed;
  return rep;
}

// Each wave after the first grows a chunked reference by at least one chunk
// (and by its predicted need): a handful reach any target the prediction
// misses by fireflies; what still waits after these is said, not hidden.
constexpr int kMaxWaves = 8;

SweepRun run_sweep(const Sweep& s, const MethodRegistry& reg, const Cache& cache, const ExecOptions& opt) {
  const std::vector<Config> configs = expand(s);
  const CacheProbe probe(cache);
  return run_sweep(s, configs, make_plan(s, configs, reg, &probe), reg, cache, opt);
}

SweepRun run_sweep(const Sweep& s, const std::vector<Config>& configs, Plan first, const MethodRegistry& reg,
                   const Cache& cache, const ExecOptions& opt) {
  SweepRun out;
  const CacheProbe probe(cache);
  out.plan = std::move(first);
  for (int wave = 0;; ++wave) {
    if (wave > 0) out.plan = make_plan(s, configs, reg, &probe);
    const ExecReport r = run_jobs(out.plan.jobs, reg, cache, opt);
    out.exec.ran += r.ran;
    out.exec.failed += r.failed;
    out.exec.failures.insert(out.exec.failures.end(), r.failures.begin(), r.failures.end());
    out.exec.interrupted = out.exec.interrupted || r.interrupted;
    out.exec.total = r.total;
    out.exec.not_run = r.not_run;
    out.exec.cached = r.total - r.not_run - r.failed - r.ran;
    // Waves: pilots, then the references' final budgets; a chunked reference
    // whose floor is still above its target grows by at least one chunk a wave.
    if (r.interrupted || r.failed || out.plan.pending_references == 0 || wave >= kMaxWaves) break;
    if (!opt.quiet)
      fmt::print(stderr, "compare: {} references had their pilot runs or chunks; planning them again\n",
                 out.plan.pending_references);
  }
  if (out.plan.pending_references && !out.exec.interrupted && !out.exec.failed)
    fmt::print(stderr, "compare: warning: {} references still short of their target noise after {} waves; their rows "
                       "are left out: run the same command again to grow them\n", out.plan.pending_references, kMaxWaves + 1);
  out.exec.cached = out.exec.total - out.exec.not_run - out.exec.failed - std::min(out.exec.ran, out.exec.total);
  return out;
}

}  // namespace bs::cmp
