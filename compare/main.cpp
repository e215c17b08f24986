// compare: every method against the ground truths over a parameter sweep.
//   compare run SWEEP.json            plan, run what the cache lacks, collect (the local default)
//   compare plan SWEEP.json           write the job list with cache keys (for other executors)
//   compare run-job PLAN.json --index I | --key K    run one job into the cache
//   compare collect PLAN.json|SWEEP.json             results table from the cache alone
//   compare regress [--update]        the accuracy regression suite against tests/baselines/
//   compare score REF.exr MINE.exr    an outside renderer's output against a reference
//   compare diff OUT_A OUT_B          two output folders row by row: what changed beyond the noise
//   compare reference SCENE.json --chunk-budget B --target-noise X --out REF.exr
//                                     a reference EXR alone, in chunks (make_reference.h)
// Formats: docs/sweep-format.md, docs/compare-output.md.
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <beamshaft/version.h>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <optional>

#include "collect.h"
#include "core/progress.h"
#include "core/cli.h"
#include "core/error.h"
#include "core/fileio.h"
#include "core/interrupt.h"
#include "core/parallel.h"
#include "executor.h"
#include "make_reference.h"
#include "output_folder.h"
#include "methods.h"
#include "regress.h"
#include "score.h"
#include "diff.h"

namespace fs = std::filesystem;
using nlohmann::json;
using namespace bs::cmp;

namespace {

std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

// The programs a sweep's outside methods run ("command"), one line each: a
// sweep file with commands is code, so nothing runs them without the user's
// --allow-commands (docs/sweep-format.md, "Outside methods").
std::vector<std::string> outside_commands(const json& sweep_as_run, const std::string& only_method = "") {
  std::vector<std::string> out;
  for (const auto& m : sweep_as_run.value("methods", json::array())) {
    if (!m.is_object() || !m.contains("command")) continue;
    if (!only_method.empty() && m.value("name", "") != only_method) continue;
    std::string line = m.value("name", "?") + ":";
    for (const auto& a : m.at("command")) line += " " + shell_quote(a.get<std::string>());
    if (m.contains("working_dir")) line += "   (in " + m.at("working_dir").get<std::string>() + ")";
    out.push_back(line);
  }
  return out;
}

void require_allowed(const std::vector<std::string>& cmds, bool allowed, bool quiet, const std::string& source) {
  if (cmds.empty()) return;
  std::string list;
  for (const auto& c : cmds) list += "\n  " + c;
  if (!allowed)
    throw bs::InputError(fmt::format("{}: this sweep runs programs (outside methods):{}\nA sweep file with commands is "
                                     "code: read it, then pass --allow-commands to run them", source, list));
  if (!quiet) fmt::print(stderr, "compare: --allow-commands: this sweep runs these programs:{}\n", list);
}

std::string default_cache() {
  const char* env = std::getenv("BEAMSHAFT_CACHE");
  return env && *env ? env : "out/cache";
}

json read_json(const std::string& path) {
  const json j = json::parse(bs::read_text_file(path), nullptr, false);
  if (j.is_discarded()) throw bs::InputError(fmt::format("{}: not valid JSON", path));
  return j;
}

// A sweep file with the registry of its methods (the built-in ones and its
// outside methods).
struct LoadedSweep {
  std::unique_ptr<MethodRegistry> reg;
  Sweep sweep;
};
LoadedSweep load_sweep_and_methods(const std::string& path) {
  const json j = read_json(path);
  auto reg = registry_for(j, path, bs::directory_of(path));
  Sweep s = parse_sweep(j, path, bs::directory_of(path), *reg);
  return {std::move(reg), std::move(s)};
}

// A plan file, or a sweep file planned now.
Plan load_plan_or_sweep(const std::string& path, const Cache& cache) {
  const json j = read_json(path);
  if (j.contains("jobs")) {
    Plan p = plan_from_json(j, path);
    const auto methods = registry_for(p.sweep, path, bs::directory_of(path));
    for (const Job& job : p.jobs) verify_job_key(job, *methods);  // a plan is a file from elsewhere
    return p;
  }
  const LoadedSweep ls = load_sweep_and_methods(path);
  return make_plan(ls.sweep, expand(ls.sweep), *ls.reg, &cache);
}

json provenance(const std::string& command, const std::string& started, const std::string& cache, const std::string& sweep,
                int threads) {
  return {{"code_version", bs::kCodeVersion},
          {"command", command},
          {"started", started},
          {"finished", bs::utc_now()},
          {"machine", {{"cores", bs::ThreadLimit::hardware_threads()}, {"threads_used", threads > 0 ? threads : bs::ThreadLimit::hardware_threads()}}},
          {"cache_dir", fs::absolute(cache).string()},
          {"sweep_file", sweep}};
}


void print_score(const Score& r, const ScoreOptions& o) {
  const Metrics& m = r.m;
  fmt::print("compare score: {}, {} {} scored ({}), candidate channel '{}'\n", r.kind, m.elements,
             r.kind == "psi" ? "bins" : "pixels", r.region.description, r.cand_channel);
  if (m.non_finite) fmt::print("  {} non-finite values in the candidate: no error can be given\n", m.non_finite);
  const std::string hi = std::isfinite(m.error_hi) ? fmt::format("{:.4g}", m.error_hi) : "unbounded";
  fmt::print("  error           {:.4g}, 95% interval [{:.4g}, {}] (relative RMS, both inputs' noise taken out)\n",
             m.error, m.error_lo, hi);
  fmt::print("  verdict         {}\n",
             m.resolved ? fmt::format("resolved: the interval is narrow enough to rank (half-width <= max({}, {} x error))",
                                      o.metrics.resolve_width, o.metrics.resolve_fraction)
                        : "NOT resolved: the interval is too wide to rank this candidate; score against a longer reference");
  fmt::print("  rel. RMS error  {:.4g} +- {:.2g} (noise included)\n", m.rel_rms, m.rel_rms_se);
  fmt::print("  noise floor     {:.4g} (the reference's own; an exact method would score this rel. RMS)\n", m.noise_floor);
  fmt::print("  max / p95 rel.  {:.4g} / {:.4g}\n", m.max_rel, m.p95_rel);
  fmt::print("  relMSE          {:.4g} (noise out: {:.4g})\n", m.rel_mse, m.rel_mse_bias);
  if (r.kind == "image") fmt::print("  HDR-FLIP        {:.4g} (mean; the reference's noise not taken out)\n", m.flip);
  if (r.cand_has_var) fmt::print("  candidate noise {:.4g}\n", m.method_noise);
  if (std::isfinite(o.time_s)) fmt::print("  time            {:.4g} s\n", o.time_s);
  for (const auto& w : r.warnings) fmt::print(stderr, "compare: warning: {}\n", w);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"compare: every method against the ground truths over a parameter sweep (docs/sweep-format.md)"};
  app.require_subcommand(1);
  std::string command;
  for (int i = 0; i < argc; ++i) command += (i ? " " : "") + std::string(argv[i]);

  std::string sweep_path, plan_path, out, cache = default_cache(), key;
  long long index = -1;
  int threads = 0, jobs = 1;
  bool quiet = false, partial = false, report = false, allow_commands = false;
  RegressOptions ropt;
  auto add_exec = [&](CLI::App* c) {
    c->add_option("--cache", cache, "Result cache folder, shared by sweeps; relative paths are from the current directory (env BEAMSHAFT_CACHE)")->capture_default_str();
    c->add_option("--threads", threads, "Worker threads in total (0 = all cores)")->check(CLI::Range(0, 4096));
    c->add_option("--jobs", jobs, "Jobs run at once, each with threads/jobs workers")->check(CLI::Range(1, 4096))->capture_default_str();
    c->add_flag("--quiet", quiet, "No progress output");
    c->add_flag("--allow-commands", allow_commands,
                "Run the sweep's outside-method commands (a sweep file with commands is code: read it first)");
  };
  CLI::App* run = app.add_subcommand("run", "Plan the sweep, run the jobs the cache lacks, collect the results");
  run->add_option("sweep", sweep_path, "Sweep file (JSON)")->required();
  run->add_option("--out", out, "Output folder (default: out/<sweep name> under the current directory)");
  run->add_flag("--report", report, "Build the HTML report afterwards (python -m reports, from the project's .venv)");
  add_exec(run);
  CLI::App* plan = app.add_subcommand("plan", "Write the sweep's job list with cache keys and cache status");
  plan->add_option("sweep", sweep_path, "Sweep file (JSON)")->required();
  plan->add_option("--out", out, "Plan file (default: out/<sweep name>/plan.json under the current directory)");
  plan->add_option("--cache", cache, "Cache folder whose status is recorded")->capture_default_str();
  CLI::App* job = app.add_subcommand("run-job", "Run one job of a plan into the cache (no-op if it is there)");
  job->add_option("plan", plan_path, "Plan file from `compare plan`")->required();
  auto* ko = job->add_option("--key", key, "Job key");
  auto* io = job->add_option("--index", index, "Job index in the plan (0-based, e.g. a Slurm array task id)");
  ko->excludes(io);
  add_exec(job);
  CLI::App* col = app.add_subcommand("collect", "Build the output folder from the cache alone");
  col->add_option("plan", plan_path, "Plan file, or a sweep file (planned again)")->required();
  col->add_option("--out", out, "Output folder (default: out/<sweep name> under the current directory)");
  col->add_option("--cache", cache, "Cache folder")->capture_default_str();
  col->add_flag("--partial", partial, "Leave out rows whose results are missing instead of failing");
  CLI::App* reg = app.add_subcommand("regress", "Run the regression sweep cold and compare with the stored baselines");
  ropt.sweep = default_regress_sweep();
  ropt.baselines = default_regress_baselines();
  ropt.out = "out/regress";
  reg->add_option("--sweep", ropt.sweep, "Regression sweep")->capture_default_str();
  reg->add_option("--baselines", ropt.baselines, "Baseline file")->capture_default_str();
  reg->add_option("--out", ropt.out, "Output folder (its cache/ is emptied first)")->capture_default_str();
  reg->add_flag("--update", ropt.update, "Rewrite the baselines from this run and say what changed");
  reg->add_option("--threads", threads, "Worker threads in total (0 = all cores)")->check(CLI::Range(0, 4096));
  reg->add_flag("--quiet", quiet, "No progress output");
  CLI::App* sc = app.add_subcommand("score", "Score an outside renderer's EXR against a reference EXR (the metrics of a results row)");
  std::string ref_path, cand_path, json_out, map_out;
  ScoreOptions so;
  double max_rel_rms = -1;
  sc->add_option("reference", ref_path, "Reference EXR (pathtracer, photon_count, or a compare run's reference_output)")->required();
  sc->add_option("candidate", cand_path, "The output to score, same size as the reference")->required();
  sc->add_option("--kind", so.kind, "image | psi (default: psi if the reference has channel psi)");
  sc->add_option("--channel", so.channel, "The candidate's value channel (default: medium for images, psi for Psi)");
  sc->add_option("--time", so.time_s, "The candidate's run time in seconds, recorded with the score")->check(CLI::NonNegativeNumber);
  sc->add_option("--psi-axis-radius", so.metrics.psi_axis_radius, "Psi: bins whose inner edge is inside this radius (length units) are left out")->check(CLI::Range(0.0, 1e9))->capture_default_str();
  sc->add_option("--psi-axis-bins", so.metrics.psi_axis_bins, "Psi: instead of the radius, leave out this many r bins at the axis")->check(CLI::Range(0, 1000000));
  sc->add_option("--floor-fraction", so.metrics.floor_fraction, "eps_floor of max_rel, as a fraction of max |ref|")->check(CLI::Range(0.0, 1.0))->capture_default_str();
  sc->add_option("--above-noise-factor", so.metrics.above_noise_factor, "above_noise (kept for old readers): rel_rms > factor x noise floor")->check(CLI::PositiveNumber)->capture_default_str();
  sc->add_option("--resolve-width", so.metrics.resolve_width, "resolved: the error's 95% half-width <= max(this, fraction x error)")->check(CLI::PositiveNumber)->capture_default_str();
  sc->add_option("--resolve-fraction", so.metrics.resolve_fraction, "the relative part of resolved")->check(CLI::Range(0.0, 10.0))->capture_default_str();
  sc->add_option("--json", json_out, "Also write the score as JSON to this file");
  sc->add_option("--map", map_out, "Also write error maps (error, rel_error, z, scored, flip) as EXR, and a PNG beside it (reference | candidate | error, with colour bars)");
  sc->add_option("--max-rel-rms", max_rel_rms, "Exit 1 if rel_rms exceeds this (or is not finite): a gate for your own CI")->check(CLI::NonNegativeNumber);
  CLI::App* df = app.add_subcommand("diff", "Two output folders row by row: each error's change and whether it exceeds both runs' noise (exit 1 if any row got significantly worse)");
  std::string diff_a, diff_b, diff_json_out;
  DiffOptions dopt;
  df->add_option("a", diff_a, "Output folder A (the old version)")->required();
  df->add_option("b", diff_b, "Output folder B (the new version)")->required();
  df->add_option("--alpha", dopt.alpha, "Family-wise false-alarm rate over the compared rows")->check(CLI::Range(1e-9, 0.5))->capture_default_str();
  df->add_option("--json", diff_json_out, "Also write the comparison as JSON to this file");
  CLI::App* rf = app.add_subcommand("reference", "Make one scene's reference EXR in chunks (cached; extend it later with a lower target)");
  ReferenceOptions ro;
  rf->add_option("scene", ro.scene, "Scene file (JSON)")->required();
  rf->add_option("--out", ro.out, "The merged reference EXR")->required();
  rf->add_option("--kind", ro.kind, "image | psi")->check(CLI::IsMember({"image", "psi"}))->capture_default_str();
  rf->add_option("--method", ro.method, "Reference method (default: pathtracer for image, photon_count for psi)");
  rf->add_option("--chunk-budget", ro.chunk_budget, "spp or photons of each chunk")->required()->check(CLI::Range(uint64_t{1}, uint64_t{1000000000000000}));
  rf->add_option("--seed", ro.seed, "Seed of chunk 0 (the others derive from it)")->check(CLI::Range(uint64_t{0}, uint64_t{1} << 62))->capture_default_str();
  auto* tn = rf->add_option("--target-noise", ro.target_noise, "Add chunks until the per-pixel noise floor reaches this")->check(CLI::Range(0.0, 1.0));
  rf->add_option("--max-chunks", ro.max_chunks, "At most this many chunks (with --target-noise)")->check(CLI::Range(uint64_t{1}, uint64_t{100000}))->capture_default_str();
  rf->add_option("--chunks", ro.chunks, "This many chunks (without --target-noise)")->check(CLI::Range(uint64_t{1}, uint64_t{100000}))->excludes(tn);
  rf->add_option("--set", ro.set, "Scene override field=value (repeatable)");
  rf->add_option("--psi-axis-radius", ro.metrics.psi_axis_radius, "Psi: bins whose inner edge is inside this radius (length units) are left out of the noise floor")->check(CLI::Range(0.0, 1e9))->capture_default_str();
  rf->add_option("--psi-axis-bins", ro.metrics.psi_axis_bins, "Psi: instead of the radius, leave out this many r bins at the axis")->check(CLI::Range(0, 1000000));
  add_exec(rf);
  if (const int rc = bs::parse_cli(app, argc, argv, "compare"); rc >= 0) return rc;

  return bs::run_tool("compare", [&]() -> int {
    bs::install_interrupt_handler();
    const bs::ThreadLimit limit(threads);
    const std::string started = bs::utc_now();
    const ExecOptions ex{threads, jobs, quiet};
    if (app.got_subcommand(run)) {
      const LoadedSweep ls = load_sweep_and_methods(sweep_path);
      const Sweep& s = ls.sweep;
      make_plan(s, expand(s), *ls.reg);  // every configuration valid before any work
      require_allowed(outside_commands(s.as_run), allow_commands, quiet, sweep_path);
      if (out.empty()) out = "out/" + s.name;
      const OutputFolder folder(out);  // held to the end: one writer per output folder
      if (folder.stale_temporaries_removed() && !quiet)
        fmt::print(stderr, "compare: removed {} temporary files an interrupted run left in {}\n",
                   folder.stale_temporaries_removed(), out);
      bs::check_writable((fs::path(out) / "results.json").string());
      const Cache c(cache);
      const SweepRun sr = run_sweep(s, *ls.reg, c, ex);
      const Plan& p = sr.plan;
      const ExecReport& r = sr.exec;
      const bool complete = !r.interrupted && r.failed == 0;
      const CollectReport cr = collect(p, c, out, provenance(command, started, cache, sweep_path, threads), !complete);
      fmt::print("compare: {} rows in {} and {}\n", cr.rows, cr.results_csv, cr.results_json);
      if (cr.removed_configs)
        fmt::print("compare: removed {} configuration folders of another sweep from {}\n", cr.removed_configs, out);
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
      return 0;
    }
    if (app.got_subcommand(plan)) {
      const LoadedSweep ls = load_sweep_and_methods(sweep_path);
      const Sweep& s = ls.sweep;
      std::optional<Cache> pc;
      if (fs::is_directory(cache)) pc.emplace(cache);
      const Plan p = make_plan(s, expand(s), *ls.reg, pc ? &*pc : nullptr);
      if (out.empty()) out = "out/" + s.name + "/plan.json";
      if (!fs::path(out).parent_path().empty()) fs::create_directories(fs::path(out).parent_path());
      json j = plan_to_json(p);
      size_t missing = 0;
      if (fs::is_directory(cache)) {
        const Cache c(cache);
        for (size_t i = 0; i < p.jobs.size(); ++i) {
          const bool have = c.has(p.jobs[i]);
          j["jobs"][i]["cached"] = have;
          missing += !have;
        }
      } else {
        missing = p.jobs.size();
      }
      j["cache_dir"] = fs::absolute(cache).string();
      bs::atomic_write_text(out, j.dump(2) + "\n");
      fmt::print("compare: plan of {} jobs ({} not in the cache {}) and {} rows in {}\n", p.jobs.size(), missing,
                 cache, p.rows.size(), out);
      if (p.pending_references)
        fmt::print("compare: {} references wait for their pilot runs: run these jobs, then plan again\n",
                   p.pending_references);
      return 0;
    }
    if (app.got_subcommand(job)) {
      const Plan p = plan_from_json(read_json(plan_path), plan_path);
      const Job* jb = nullptr;
      if (index >= 0) {
        if (static_cast<size_t>(index) >= p.jobs.size())
          throw bs::InputError(fmt::format("--index {}: the plan has {} jobs", index, p.jobs.size()));
        jb = &p.jobs[static_cast<size_t>(index)];
      } else if (!key.empty()) {
        try { jb = &p.job(key); } catch (const std::out_of_range&) { throw bs::InputError("--key " + key + ": no such job in the plan"); }
      } else {
        throw bs::InputError("run-job: give --index or --key");
      }
      require_allowed(outside_commands(p.sweep, jb->method), allow_commands, quiet, plan_path);
      const Cache c(cache);
      const auto methods = registry_for(p.sweep, plan_path, bs::directory_of(plan_path));
      const JobOutcome o = run_job(*jb, *methods, c, threads, quiet);
      if (o.status == JobStatus::Failed) throw std::runtime_error(jb->label() + ": " + o.error);
      if (o.status == JobStatus::Interrupted) return 130;
      fmt::print("compare: {} {} -> {} ({:.1f} s)\n", o.status == JobStatus::Ran ? "ran" : "found", jb->label(),
                 c.path(jb->key), o.seconds);
      return 0;
    }
    if (app.got_subcommand(col)) {
      const Cache c(cache);
      const Plan p = load_plan_or_sweep(plan_path, c);
      if (out.empty()) out = "out/" + p.sweep.at("name").get<std::string>();
      const OutputFolder folder(out);
      const CollectReport cr = collect(p, c, out, provenance(command, started, cache, plan_path, threads), partial);
      fmt::print("compare: {} rows ({} missing) in {} and {}\n", cr.rows, cr.missing, cr.results_csv, cr.results_json);
      if (cr.removed_configs)
        fmt::print("compare: removed {} configuration folders of another sweep from {}\n", cr.removed_configs, out);
      return 0;
    }
    if (app.got_subcommand(sc)) {
      const std::string map_png = map_out.empty() ? "" : std::filesystem::path(map_out).replace_extension(".png").string();
      if (!map_out.empty() && map_png == map_out)
        throw bs::InputError(fmt::format("--map {}: name the EXR (its PNG is written beside it)", map_out));
      for (const std::string& f : {json_out, map_out, map_png})
        if (!f.empty()) bs::check_writable(f);
      const bs::Image ref = bs::read_exr(ref_path), cand = bs::read_exr(cand_path);
      const Score r = score_outputs(ref, cand, so);
      print_score(r, so);
      if (!json_out.empty()) {
        json j = score_json(r, so);
        j["reference_file"] = ref_path;
        j["candidate_file"] = cand_path;
        j["code_version"] = bs::kCodeVersion;
        bs::atomic_write_text(json_out, j.dump(2) + "\n");
      }
      if (!map_out.empty()) {
        bs::OutputSet maps;
        maps.add(map_out, bs::byte_view(bs::encode_exr(r.maps, map_out)));
        maps.add(map_png, bs::byte_view(encode_score_png(ref, cand, r, map_png)));
        maps.commit();
      }
      if (max_rel_rms >= 0 && !(r.m.rel_rms <= max_rel_rms)) {
        fmt::print(stderr, "compare: rel_rms {} exceeds --max-rel-rms {}\n", r.m.rel_rms, max_rel_rms);
        return 1;
      }
      return 0;
    }
    if (app.got_subcommand(df)) {
      if (!diff_json_out.empty()) bs::check_writable(diff_json_out);
      const DiffResult d = diff_folders(diff_a, diff_b, dopt);
      fmt::print("{}", diff_text(d, diff_a, diff_b));
      if (!diff_json_out.empty()) bs::atomic_write_text(diff_json_out, diff_json(d, diff_a, diff_b).dump(2) + "\n");
      return d.worse > 0 ? 1 : 0;
    }
    if (app.got_subcommand(rf)) return make_reference(ro, Cache(cache), ex, command);
    ropt.exec = ex;
    return run_regress(ropt, default_registry(), command);
  });
}
