// `narrowbeam psi SCENE.json --model proposed|direct|single --out FILE.exr`:
// writes FILE.exr (channel "psi", photon_count's layout), FILE.json (grid,
// beam parameters, effective scene) and FILE.csv (moments at the planes z_i),
// all three written and verified before any replaces an old file (a full disk
// changes none of them). A non-finite value in the grid writes
// FILE.nonfinite.exr instead and exits 3 (core/util/output_check.h).
#include "psi/psi_cli.h"

#include <fmt/format.h>

#include <beamshaft/version.h>
#include <memory>

#include "core/cli.h"
#include "core/util/fileio.h"
#include "core/util/image.h"
#include "core/util/interrupt.h"
#include "core/util/output_check.h"
#include "core/util/parallel.h"
#include "psi/psi_model.h"

namespace bs::nb {

namespace {
std::string sibling(const std::string& exr, const std::string& ext) {
  const std::string suffix = ".exr";
  if (exr.size() > suffix.size() && exr.compare(exr.size() - suffix.size(), suffix.size(), suffix) == 0)
    return exr.substr(0, exr.size() - suffix.size()) + ext;
  return exr + ext;
}

std::string moments_csv(const nlohmann::json& m) {
  std::string out = "z,M0,M0_se,M2,M2_se,r2,r2_se,alpha,beta,r_th\n";
  for (size_t i = 0; i < m["z"].size(); ++i) {
    out += fmt::format("{:.17g},{:.17g},0,{:.17g},0,{:.17g},0,{:.17g},{:.17g},{}\n", m["z"][i].get<double>(),
                       m["M0"][i].get<double>(), m["M2"][i].get<double>(), m["r2"][i].get<double>(),
                       m["alpha"][i].get<double>(), m["beta"][i].get<double>(),
                       m["r_th"][i].is_string() ? std::string("inf") : fmt::format("{:.17g}", m["r_th"][i].get<double>()));
  }
  return out;
}

struct PsiOptions {
  CommonOptions common;
  std::string model;
  std::string m2_variant;
};
}  // namespace

Subcommand add_psi_command(CLI::App& app) {
  auto opts = std::make_shared<PsiOptions>();
  CLI::App* sub = app.add_subcommand("psi", "Psi(z, r) of a narrow-beam model on the scene's psi grid");
  add_common_options(*sub, opts->common, "psi.exr");
  sub->add_option("--model", opts->model, "single | direct | proposed")
      ->required()
      ->check(CLI::IsMember(psi_model_names()));
  sub->add_option("--m2-variant", opts->m2_variant,
                  "Override narrowbeam.m2_variant: paper (Eq. 24 as corrected) | fermi-eyges")
      ->check(CLI::IsMember(choice_names<M2Variant>()));
  Subcommand s;
  s.app = sub;
  s.run = [opts]() -> int {
    CommonOptions o = opts->common;
    if (!opts->m2_variant.empty()) o.sets.push_back("narrowbeam.m2_variant=" + opts->m2_variant);
    const Scene scene = load_common(o);
    if (o.dump_scene) {
      fmt::print("{}\n", scene.effective.dump(2));
      return 0;
    }
    const auto method = make_psi_method(opts->model);
    const std::string json_path = sibling(o.out, ".json"), csv_path = sibling(o.out, ".csv");
    for (const std::string& f : {o.out, json_path, csv_path}) check_writable(f);
    install_interrupt_handler();
    const ThreadLimit limit(o.threads);
    RunSettings rs;
    rs.seed = o.seed;
    rs.threads = o.threads;
    rs.quiet = o.quiet;
    RunResult r = method->run(scene, rs);
    for (const auto& [k, v] : common_metadata(scene, o, "narrowbeam psi")) r.out.meta[k] = v;
    require_finite_output(r.out, o.out);
    const nlohmann::json moments = nlohmann::json::parse(r.out.meta.at("moments"));
    nlohmann::json j = {{"tool", "narrowbeam psi"},
                        {"method", method->name()},
                        {"method_version", method->version()},
                        {"code_version", kCodeVersion},
                        {"scene_file", scene.source},
                        {"scene", scene.effective},
                        {"derived", scene.derived()},
                        {"m2_variant", r.out.meta.at("m2_variant")},
                        {"axis_samples", std::stoll(r.out.meta.at("axis_samples"))},
                        {"axis_length", std::stod(r.out.meta.at("axis_length"))},
                        {"axis_interpolation_error", std::stod(r.out.meta.at("axis_interpolation_error"))},
                        {"phase_B", std::stod(r.out.meta.at("phase_B"))},
                        {"phase_B_source", r.out.meta.at("phase_B_source")},
                        {"accuracy", r.out.meta.at("accuracy")},
                        {"preprocess_s", r.preprocess_seconds},
                        {"wall_time_s", r.preprocess_seconds + r.run_seconds},
                        {"interrupted", r.interrupted},
                        {"grid", nlohmann::json::parse(r.out.meta.at("grid"))},
                        {"beam_params", moments}};
    OutputSet outputs;
    outputs.add(o.out, byte_view(encode_exr(r.out, o.out)));
    outputs.add(json_path, j.dump(2) + "\n");
    outputs.add(csv_path, moments_csv(moments));
    outputs.commit();
    if (!o.quiet)
      fmt::print(stderr, "narrowbeam psi --model {}: pre-process {:.3f} s, run {:.3f} s -> {}\n", method->name(),
                 r.preprocess_seconds, r.run_seconds, o.out);
    return r.interrupted ? 130 : 0;
  };
  return s;
}

}  // namespace bs::nb
