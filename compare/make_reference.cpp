#include "make_reference.h"

#include <fmt/format.h>

#include <filesystem>

#include "collect.h"
#include "core/util/error.h"
#include "core/util/fileio.h"
#include "metrics.h"
#include "methods.h"

namespace bs::cmp {

namespace fs = std::filesystem;
using nlohmann::json;

json reference_sweep(const ReferenceOptions& o) {
  json ref = {{"method", o.method.empty() ? (o.kind == "image" ? "pathtracer" : "photon_count") : o.method},
              {"budget", o.chunk_budget},
              {"seed", o.seed}};
  if (o.target_noise > 0) {
    ref["target_noise"] = o.target_noise;
    ref["max_chunks"] = o.max_chunks;
  } else if (o.chunks > 1) {
    ref["chunks"] = o.chunks;
  }
  return {{"name", "reference"},
          {"description", "compare reference " + o.scene},
          {"scene", fs::absolute(o.scene).string()},
          {"set", o.set},
          {"kinds", {o.kind}},
          {"methods", json::array()},
          {"reference", {{o.kind, ref}}},
          {"metrics", metrics_spec_json(o.metrics)}};
}

int make_reference(const ReferenceOptions& o, const Cache& cache, const ExecOptions& ex, const std::string& command) {
  if (o.chunk_budget == 0) throw InputError("compare reference: give --chunk-budget (spp or photons per chunk)");
  const auto parsed = output_kind_from(o.kind);
  if (!parsed) throw InputError(fmt::format("compare reference: --kind {}: must be image or psi", o.kind));
  const OutputKind kind = *parsed;
  check_writable(o.out);
  const json j = reference_sweep(o);
  const Sweep s = parse_sweep(j, "compare reference", fs::current_path().string(), default_registry());
  const SweepRun run = run_sweep(s, default_registry(), cache, ex);
  if (run.exec.interrupted) {
    fmt::print(stderr, "compare: interrupted; the chunks done are cached: run the same command again to continue\n");
    return 130;
  }
  if (run.exec.failed) {
    for (const auto& f : run.exec.failures) fmt::print(stderr, "compare: FAILED {}\n", f);
    return 1;
  }
  if (run.plan.references.size() != 1)
    throw std::runtime_error("compare reference: the reference did not settle (see the warning above)");
  const PlannedReference& pr = run.plan.references.front();
  auto ref = load_reference(run.plan, cache, pr.keys);
  if (!ref) throw std::runtime_error("compare reference: a chunk vanished from the cache " + cache.dir());
  Image& img = ref->out;
  const std::string ch = value_channel(kind);
  const Region region = make_region(kind, img.width, img.height, s.metrics, psi_dr_of(img));
  const double nf = reference_noise_floor(kind, img.width, img.height, img.channel(ch),
                                          img.channel_index(ch + ".var") < 0 ? nullptr : &img.channel(ch + ".var"),
                                          s.metrics, psi_dr_of(img));
  img.meta["reference_noise_floor"] = fmt::format("{:.9g}", nf);
  img.meta["reference_region"] = region.description;
  img.meta["reference_seconds"] = fmt::format("{:.6g}", ref->run_seconds + ref->preprocess_seconds);
  img.meta["reference_command"] = command;
  write_exr(o.out, img);
  const std::string target = o.target_noise > 0 ? fmt::format(" (target {:.4g})", o.target_noise) : "";
  fmt::print("compare: reference {} -> {}: {} chunk{}, {} {} in all, noise floor {:.4g}{} over {}, {:.1f} s of runs\n",
             pr.label, o.out, pr.keys.size(), pr.keys.size() == 1 ? "" : "s", ref->samples_done,
             run.plan.job(pr.keys.front()).budget_unit, nf, target, region.description,
             ref->run_seconds + ref->preprocess_seconds);
  if (o.target_noise > 0 && !(nf <= o.target_noise))
    fmt::print(stderr, "compare: warning: the noise floor {:.4g} is above the target {:.4g}: max_chunks ({}) "
                       "was reached\n", nf, o.target_noise, o.max_chunks);
  return 0;
}

}  // namespace bs::cmp
