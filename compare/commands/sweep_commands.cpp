// compare run / plan / run-job / collect: a sweep from its file to its
// output folder (docs/sweep-format.md, docs/distributed.md).
#include <fmt/format.h>

#include <cstdlib>
#include <filesystem>
#include <memory>
#include <optional>

#include "commands.h"
#include "compare/collect.h"
#include "compare/methods.h"
#include "compare/output_folder.h"
#include "compare/reference_target.h"
#include "core/util/error.h"
#include "core/util/fileio.h"
#include "core/util/parallel.h"

namespace bs::cmp {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

void print_removed(const CollectReport& cr, const std::string& out) {
  if (cr.removed_configs)
    fmt::print("compare: removed {} configuration folders of another sweep from {}\n", cr.removed_configs, out);
}

// python -m reports on the output folder (with --report), else how to.
void build_report(const std::string& out, bool report) {
  const std::string report_dir = (fs::path(out) / "report").string();
  const std::string py = std::string(BS_SOURCE_DIR) + "/.venv/bin/python";
  if (report) {
    const std::string cmd = fmt::format("cd {} && {} -m reports {}", shell_quote(BS_SOURCE_DIR), shell_quote(py),
                                        shell_quote(fs::absolute(out).string()));
    if (std::system(cmd.c_str()) != 0) throw std::runtime_error("report builder failed: " + cmd);
    fmt::print("compare: report in {}/index.html\n", fs::absolute(report_dir).string());
  } else {
    fmt::print("compare: build the report with: (cd {} && .venv/bin/python -m reports {}) -> {}/index.html\n",
               BS_SOURCE_DIR, fs::absolute(out).string(), fs::absolute(report_dir).string());
  }
}

// What plan and collect both take: one input file, --out and --cache.
struct FileOutCache {
  std::string in, out;
  std::string cache = default_cache();
  void add_to(CLI::App* c, const char* in_name, const char* in_help, const char* out_help, const char* cache_help) {
    c->add_option(in_name, in, in_help)->required();
    c->add_option("--out", out, out_help);
    c->add_option("--cache", cache, cache_help)->capture_default_str();
  }
};

}  // namespace

Command add_run_command(CLI::App& app) {
  struct Args {
    std::string sweep, out;
    bool report = false;
    ExecFlags ex;
  };
  auto a = std::make_shared<Args>();
  CLI::App* run = app.add_subcommand("run", "Plan the sweep, run the jobs the cache lacks, collect the results");
  run->add_option("sweep", a->sweep, "Sweep file (JSON)")->required();
  run->add_option("--out", a->out, "Output folder (default: out/<sweep name> under the current directory)");
  run->add_flag("--report", a->report, "Build the HTML report afterwards (python -m reports, from the project's .venv)");
  a->ex.add_to(*run);
  return {run, [a](const Invocation& inv) -> int {
    const ThreadLimit limit(a->ex.threads);
    const LoadedSweep ls = load_sweep_and_methods(a->sweep);
    const Sweep& s = ls.sweep;
    const std::vector<Config> configs = expand(s);
    Plan first = make_plan(s, configs, *ls.reg, ExistingCache(a->ex.cache).probe());  // every configuration valid before any work
    require_allowed(outside_commands(s.as_run), a->ex.allow_commands, a->ex.quiet, a->sweep);
    const std::string out = a->out.empty() ? "out/" + s.name : a->out;
    const OutputFolder folder(out);  // held to the end: one writer per output folder
    if (folder.stale_temporaries_removed() && !a->ex.quiet)
      fmt::print(stderr, "compare: removed {} temporary files an interrupted run left in {}\n",
                 folder.stale_temporaries_removed(), out);
    check_writable((fs::path(out) / "results.json").string());
    const Cache c(a->ex.cache);
    const SweepRun sr = run_sweep(s, configs, std::move(first), *ls.reg, c, a->ex.exec());
    const ExecReport& r = sr.exec;
    const bool complete = !r.interrupted && r.failed == 0;
    const CollectReport cr = collect(sr.plan, c, out, provenance(inv, a->ex.cache, a->sweep, a->ex.threads), !complete);
    fmt::print("compare: {} rows in {} and {}\n", cr.rows, cr.results_csv, cr.results_json);
    print_removed(cr, out);
    if (r.interrupted) {
      fmt::print(stderr, "compare: interrupted with {} of {} jobs done ({} rows left out); run the same command "
                         "again to continue\n", r.cached + r.ran, r.total, cr.missing);
      return 130;
    }
    if (r.failed) {
      for (const auto& f : r.failures) fmt::print(stderr, "compare: FAILED {}\n", f);
      fmt::print(stderr, "compare: {} jobs failed; {} rows left out\n", r.failed, cr.missing);
      return 1;
    }
    build_report(out, a->report);
    return 0;
  }};
}

Command add_plan_command(CLI::App& app) {
  auto a = std::make_shared<FileOutCache>();
  CLI::App* plan = app.add_subcommand("plan", "Write the sweep's job list with cache keys and cache status");
  a->add_to(plan, "sweep", "Sweep file (JSON)", "Plan file (default: out/<sweep name>/plan.json under the current directory)",
            "Cache folder whose status is recorded");
  return {plan, [a](const Invocation&) -> int {
    const std::string& cache = a->cache;
    const LoadedSweep ls = load_sweep_and_methods(a->in);
    const Sweep& s = ls.sweep;
    const ExistingCache existing(cache);
    const Cache* pc = existing.cache();
    const Plan p = make_plan(s, expand(s), *ls.reg, existing.probe());
    const std::string out = a->out.empty() ? "out/" + s.name + "/plan.json" : a->out;
    if (!fs::path(out).parent_path().empty()) fs::create_directories(fs::path(out).parent_path());
    json j = plan_to_json(p);
    size_t missing = 0;
    if (pc) {
      for (size_t i = 0; i < p.jobs.size(); ++i) {
        const bool have = pc->has(p.jobs[i]);
        j["jobs"][i]["cached"] = have;
        missing += !have;
      }
    } else {
      missing = p.jobs.size();
    }
    // For other executors' logs (python -m cluster): compare's own words.
    for (size_t i = 0; i < p.jobs.size(); ++i) j["jobs"][i]["label"] = p.jobs[i].label();
    j["cache_dir"] = fs::absolute(cache).string();
    atomic_write_text(out, j.dump(2) + "\n");
    fmt::print("compare: plan of {} jobs ({} not in the cache {}) and {} rows in {}\n", p.jobs.size(), missing, cache,
               p.rows.size(), out);
    if (p.pending_references)
      fmt::print("compare: {} references wait for their pilot runs: run these jobs, then plan again\n",
                 p.pending_references);
    return 0;
  }};
}

Command add_run_job_command(CLI::App& app) {
  struct Args {
    std::string plan, key;
    long long index = -1;
    ExecFlags ex;
  };
  auto a = std::make_shared<Args>();
  CLI::App* job = app.add_subcommand("run-job", "Run one job of a plan into the cache (no-op if it is there)");
  job->add_option("plan", a->plan, "Plan file from `compare plan`")->required();
  auto* ko = job->add_option("--key", a->key, "Job key");
  auto* io = job->add_option("--index", a->index, "Job index in the plan (0-based, e.g. a Slurm array task id)");
  ko->excludes(io);
  a->ex.add_to(*job);
  return {job, [a](const Invocation&) -> int {
    const ThreadLimit limit(a->ex.threads);
    const Plan p = plan_from_json(read_json(a->plan), a->plan);
    const Job* jb = nullptr;
    if (a->index >= 0) {
      if (static_cast<size_t>(a->index) >= p.jobs.size())
        throw InputError(fmt::format("--index {}: the plan has {} jobs", a->index, p.jobs.size()));
      jb = &p.jobs[static_cast<size_t>(a->index)];
    } else if (!a->key.empty()) {
      try {
        jb = &p.job(a->key);
      } catch (const std::out_of_range&) {
        throw InputError("--key " + a->key + ": no such job in the plan");
      }
    } else {
      throw InputError("run-job: give --index or --key");
    }
    require_allowed(outside_commands(p.sweep, jb->method), a->ex.allow_commands, a->ex.quiet, a->plan);
    const Cache c(a->ex.cache);
    const auto methods = registry_for(p.sweep, a->plan, directory_of(a->plan));
    const JobOutcome o = run_job(*jb, *methods, c, a->ex.threads, a->ex.quiet);
    if (o.status == JobStatus::Failed) throw std::runtime_error(jb->label() + ": " + o.error);
    if (o.status == JobStatus::Interrupted) return 130;
    fmt::print("compare: {} {} -> {} ({:.1f} s)\n", o.status == JobStatus::Ran ? "ran" : "found", jb->label(),
               c.path(jb->key), o.seconds);
    return 0;
  }};
}

Command add_collect_command(CLI::App& app) {
  struct Args : FileOutCache {
    bool partial = false;
  };
  auto a = std::make_shared<Args>();
  CLI::App* col = app.add_subcommand("collect", "Build the output folder from the cache alone");
  a->add_to(col, "plan", "Plan file, or a sweep file (planned again)",
            "Output folder (default: out/<sweep name> under the current directory)", "Cache folder");
  col->add_flag("--partial", a->partial, "Leave out rows whose results are missing instead of failing");
  return {col, [a](const Invocation& inv) -> int {
    const Cache c(a->cache);
    const Plan p = load_plan_or_sweep(a->in, c);
    const std::string out = a->out.empty() ? "out/" + p.sweep.at("name").get<std::string>() : a->out;
    const OutputFolder folder(out);
    const CollectReport cr = collect(p, c, out, provenance(inv, a->cache, a->in, 0), a->partial);
    fmt::print("compare: {} rows ({} missing) in {} and {}\n", cr.rows, cr.missing, cr.results_csv, cr.results_json);
    print_removed(cr, out);
    return 0;
  }};
}

Command add_status_command(CLI::App& app) {
  struct Args {
    std::string plan;
    std::string cache = default_cache();
  };
  auto a = std::make_shared<Args>();
  CLI::App* st = app.add_subcommand("status", "Which of a plan's jobs have a valid result in the cache, as JSON (for other executors)");
  st->add_option("plan", a->plan, "Plan file from `compare plan`")->required();
  st->add_option("--cache", a->cache, "Cache folder")->capture_default_str();
  return {st, [a](const Invocation&) -> int {
            const Plan p = plan_from_json(read_json(a->plan), a->plan);
            const Cache c(a->cache);
            json cached = json::array();
            size_t missing = 0;
            for (const Job& jb : p.jobs) {
              const bool have = c.has(jb);  // loads and validates, as collect will
              cached.push_back(have);
              missing += !have;
            }
            fmt::print("{}\n", json{{"plan", a->plan}, {"cache", c.dir()}, {"cached", cached}, {"missing", missing}}.dump());
            return 0;
          }};
}

}  // namespace bs::cmp
