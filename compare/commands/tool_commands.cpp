// compare regress / score / diff / reference: the tools around sweeps.
#include <fmt/format.h>

#include <beamshaft/version.h>
#include <cmath>
#include <filesystem>
#include <memory>

#include "commands.h"
#include "compare/diff.h"
#include "compare/make_reference.h"
#include "compare/methods.h"
#include "compare/regress.h"
#include "compare/score.h"
#include "core/util/error.h"
#include "core/util/fileio.h"
#include "core/util/parallel.h"

namespace bs::cmp {

using nlohmann::json;

namespace {

void print_score(const Score& r, const ScoreOptions& o) {
  const Metrics& m = r.m;
  fmt::print("compare score: {}, {} {} scored ({}), candidate channel '{}'\n", to_string(r.kind), m.elements,
             r.kind == OutputKind::Psi ? "bins" : "pixels", r.region.description, r.cand_channel);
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
  if (r.kind == OutputKind::Image) fmt::print("  HDR-FLIP        {:.4g} (mean; the reference's noise not taken out)\n", m.flip);
  if (r.cand_has_var) fmt::print("  candidate noise {:.4g}\n", m.method_noise);
  if (std::isfinite(o.time_s)) fmt::print("  time            {:.4g} s\n", o.time_s);
  for (const auto& w : r.warnings) fmt::print(stderr, "compare: warning: {}\n", w);
}

}  // namespace

Command add_regress_command(CLI::App& app) {
  struct Args {
    RegressOptions opt;
    int threads = 0;
    bool quiet = false;
  };
  auto a = std::make_shared<Args>();
  CLI::App* reg = app.add_subcommand("regress", "Run the regression sweep cold and compare with the stored baselines");
  a->opt.sweep = default_regress_sweep();
  a->opt.baselines = default_regress_baselines();
  a->opt.out = "out/regress";
  reg->add_option("--sweep", a->opt.sweep, "Regression sweep")->capture_default_str();
  reg->add_option("--baselines", a->opt.baselines, "Baseline file")->capture_default_str();
  reg->add_option("--out", a->opt.out, "Output folder (its cache/ is emptied first)")->capture_default_str();
  reg->add_flag("--update", a->opt.update, "Rewrite the baselines from this run and say what changed");
  reg->add_option("--threads", a->threads, "Worker threads in total (0 = all cores)")->check(CLI::Range(0, 4096));
  reg->add_flag("--quiet", a->quiet, "No progress output");
  return {reg, [a](const Invocation& inv) -> int {
            const ThreadLimit limit(a->threads);
            a->opt.exec = {a->threads, 1, a->quiet};
            return run_regress(a->opt, default_registry(), inv.command);
          }};
}

Command add_score_command(CLI::App& app) {
  struct Args {
    std::string ref, cand, json_out, map_out;
    ScoreOptions so;
    double max_rel_rms = -1;
  };
  auto a = std::make_shared<Args>();
  ScoreOptions& so = a->so;
  CLI::App* sc = app.add_subcommand("score", "Score an outside renderer's EXR against a reference EXR (the metrics of a results row)");
  sc->add_option("reference", a->ref, "Reference EXR (pathtracer, photon_count, or a compare run's reference_output)")->required();
  sc->add_option("candidate", a->cand, "The output to score, same size as the reference")->required();
  sc->add_option("--kind", so.kind, "image | psi (default: psi if the reference has channel psi)");
  sc->add_option("--channel", so.channel, "The candidate's value channel (default: medium for images, psi for Psi)");
  sc->add_option("--time", so.time_s, "The candidate's run time in seconds, recorded with the score")->check(CLI::NonNegativeNumber);
  sc->add_option("--psi-axis-radius", so.metrics.psi_axis_radius, "Psi: bins whose inner edge is inside this radius (length units) are left out")->check(CLI::Range(0.0, 1e9))->capture_default_str();
  sc->add_option("--psi-axis-bins", so.metrics.psi_axis_bins, "Psi: instead of the radius, leave out this many r bins at the axis")->check(CLI::Range(0, 1000000));
  sc->add_option("--floor-fraction", so.metrics.floor_fraction, "eps_floor of max_rel, as a fraction of max |ref|")->check(CLI::Range(0.0, 1.0))->capture_default_str();
  sc->add_option("--above-noise-factor", so.metrics.above_noise_factor, "above_noise (kept for old readers): rel_rms > factor x noise floor")->check(CLI::PositiveNumber)->capture_default_str();
  sc->add_option("--resolve-width", so.metrics.resolve_width, "resolved: the error's 95% half-width <= max(this, fraction x error)")->check(CLI::PositiveNumber)->capture_default_str();
  sc->add_option("--resolve-fraction", so.metrics.resolve_fraction, "the relative part of resolved")->check(CLI::Range(0.0, 10.0))->capture_default_str();
  sc->add_option("--json", a->json_out, "Also write the score as JSON to this file");
  sc->add_option("--map", a->map_out, "Also write error maps (error, rel_error, z, scored, flip) as EXR, and a PNG beside it (reference | candidate | error, with colour bars)");
  sc->add_option("--max-rel-rms", a->max_rel_rms, "Exit 1 if rel_rms exceeds this (or is not finite): a gate for your own CI")->check(CLI::NonNegativeNumber);
  return {sc, [a](const Invocation&) -> int {
            const std::string& map_out = a->map_out;
            const std::string map_png =
                map_out.empty() ? "" : std::filesystem::path(map_out).replace_extension(".png").string();
            if (!map_out.empty() && map_png == map_out)
              throw InputError(fmt::format("--map {}: name the EXR (its PNG is written beside it)", map_out));
            for (const std::string& f : {a->json_out, map_out, map_png})
              if (!f.empty()) check_writable(f);
            const Image ref = read_exr(a->ref), cand = read_exr(a->cand);
            const Score r = score_outputs(ref, cand, a->so);
            print_score(r, a->so);
            if (!a->json_out.empty()) {
              json j = score_json(r, a->so);
              j["reference_file"] = a->ref;
              j["candidate_file"] = a->cand;
              j["code_version"] = kCodeVersion;
              atomic_write_text(a->json_out, j.dump(2) + "\n");
            }
            if (!map_out.empty()) {
              OutputSet maps;
              maps.add(map_out, byte_view(encode_exr(r.maps, map_out)));
              maps.add(map_png, byte_view(encode_score_png(ref, cand, r, map_png)));
              maps.commit();
            }
            if (a->max_rel_rms >= 0 && !(r.m.rel_rms <= a->max_rel_rms)) {
              fmt::print(stderr, "compare: rel_rms {} exceeds --max-rel-rms {}\n", r.m.rel_rms, a->max_rel_rms);
              return 1;
            }
            return 0;
          }};
}

Command add_diff_command(CLI::App& app) {
  struct Args {
    std::string a, b, json_out;
    DiffOptions opt;
  };
  auto a = std::make_shared<Args>();
  CLI::App* df = app.add_subcommand("diff", "Two output folders row by row: each error's change and whether it exceeds both runs' noise (exit 1 if any row got significantly worse)");
  df->add_option("a", a->a, "Output folder A (the old version)")->required();
  df->add_option("b", a->b, "Output folder B (the new version)")->required();
  df->add_option("--alpha", a->opt.alpha, "Family-wise false-alarm rate over the compared rows")->check(CLI::Range(1e-9, 0.5))->capture_default_str();
  df->add_option("--json", a->json_out, "Also write the comparison as JSON to this file");
  return {df, [a](const Invocation&) -> int {
            if (!a->json_out.empty()) check_writable(a->json_out);
            const DiffResult d = diff_folders(a->a, a->b, a->opt);
            fmt::print("{}", diff_text(d, a->a, a->b));
            if (!a->json_out.empty()) atomic_write_text(a->json_out, diff_json(d, a->a, a->b).dump(2) + "\n");
            return d.worse > 0 ? 1 : 0;
          }};
}

Command add_reference_command(CLI::App& app) {
  struct Args {
    ReferenceOptions ro;
    ExecFlags ex;
  };
  auto a = std::make_shared<Args>();
  ReferenceOptions& ro = a->ro;
  CLI::App* rf = app.add_subcommand("reference", "Make one scene's reference EXR in chunks (cached; extend it later with a lower target)");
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
  a->ex.add_to(*rf);
  return {rf, [a](const Invocation& inv) -> int {
            const ThreadLimit limit(a->ex.threads);
            return make_reference(a->ro, Cache(a->ex.cache), a->ex.exec(), inv.command);
          }};
}

}  // namespace bs::cmp
