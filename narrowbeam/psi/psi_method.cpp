// The Method wrapper shared by the three Psi models: pre-process, rows in
// parallel (each row a pure function of the scene: thread-count independent),
// metadata, and the finiteness check of every bin.
#include <fmt/format.h>

#include <atomic>
#include <beamshaft/version.h>
#include <cmath>
#include <map>
#include <stdexcept>

#include "core/util/error.h"
#include "core/util/interrupt.h"
#include "core/util/parallel.h"
#include "core/util/progress.h"
#include "psi_model.h"

namespace bs::nb {

const std::vector<std::string>& psi_model_names() {
  static const std::vector<std::string> names{"single", "direct", "proposed"};
  return names;
}

std::unique_ptr<PsiModel> make_psi_model(const std::string& model) {
  if (model == "proposed") return make_proposed_model();
  if (model == "direct") return make_direct_model();
  if (model == "single") return make_single_model();
  throw InputError(fmt::format("--model '{}': expected single, direct or proposed", model));
}

nlohmann::json psi_grid_json(const PsiGrid& g) {
  return bs::psi_grid_json(g,
                           "bin-volume averages of the scattered fluence, W/m^2 for the beam's power; not values at "
                           "the bin centre",
                           "none: the narrow-beam models are deterministic");
}

nlohmann::json psi_moments_json(const BeamParams& bp, const PsiGrid& g, double power) {
  nlohmann::json z = nlohmann::json::array(), M0 = z, M2 = z, r2 = z, zero = z, alpha = z, beta = z, r_th = z;
  for (int i = 0; i <= g.nz; ++i) {
    const double zi = i * g.dz();
    const auto p = bp.at(zi);
    z.push_back(zi);
    M0.push_back(power * p.M0);
    M2.push_back(power * p.M2);
    r2.push_back(p.M0 > 0 ? p.M2 / p.M0 : 0.0);
    zero.push_back(0.0);
    alpha.push_back(power * p.alpha);
    beta.push_back(p.beta);
    r_th.push_back(std::isfinite(p.r_th) ? nlohmann::json(p.r_th) : nlohmann::json("inf"));
  }
  return {{"z", z},
          {"definition", "narrow-beam theory (M2 variant " + to_string(bp.variant) +
                             "): M0 = scattered flux through the plane z (W), M2 = its r^2 moment (W length^2), "
                             "r2 = M2/M0 (length^2); alpha (W/length), beta (length) of the heuristic Psi; r_th "
                             "the boundary-tube radius for psi_threshold (per unit power)"},
          {"M0", M0}, {"M0_se", zero}, {"M2", M2}, {"M2_se", zero}, {"r2", r2}, {"r2_se", zero},
          {"alpha", alpha}, {"beta", beta}, {"r_th", r_th}};
}

namespace {

class PsiMethod final : public Method {
 public:
  explicit PsiMethod(std::unique_ptr<PsiModel> m) : model_(std::move(m)) {}
  std::string name() const override { return model_->name(); }
  bool produces_psi() const override { return true; }
  bool deterministic() const override { return true; }
  std::string version() const override { return model_->version(); }

  RunResult run(const Scene& scene, const RunSettings& settings) const override {
    model_->validate(scene);
    const PsiGrid& g = scene.psi;
    if (g.beam < 0 || static_cast<size_t>(g.beam) >= scene.beams.size())
      throw InputError(fmt::format("{}: psi.beam: no beam {}", scene.source, g.beam));
    const double t0 = now_seconds();
    std::string axis_warning;
    const PsiContext ctx = preprocess(scene, &axis_warning);
    if (!axis_warning.empty() && !settings.quiet) fmt::print(stderr, "{}\n", axis_warning);
    const double t1 = now_seconds();

    RunResult res;
    res.preprocess_seconds = t1 - t0;
    res.out = Image(g.nr, g.nz);
    std::vector<double> rows(static_cast<size_t>(g.nz) * g.nr, 0.0);
    res.interrupted = evaluate_rows(ctx, settings.quiet, &rows);
    write_channel(rows, g, scene.beams[g.beam].power(), &res.out.add_channel("psi"));
    res.run_seconds = now_seconds() - t1;
    res.samples_done = res.interrupted ? 0 : 1;
    res.out.meta = metadata(ctx, settings, res, axis_warning);
    return res;
  }

 private:
  PsiContext preprocess(const Scene& scene, std::string* axis_warning) const {
    PsiContext ctx;
    ctx.scene = &scene;
    ctx.axis = axis_medium(scene, scene.psi.beam);
    ctx.variant = scene.narrowbeam.m2_variant;
    ctx.params = beam_params_for_scene(scene, scene.psi.beam, scene.psi.z_max, axis_warning);
    return ctx;
  }

  // Rows in parallel into rows (per unit power); true if interrupted.
  bool evaluate_rows(const PsiContext& ctx, bool quiet, std::vector<double>* rows) const {
    const PsiGrid& g = ctx.scene->psi;
    std::atomic<bool> stopped{false};
    Progress progress(fmt::format("psi {}", model_->name()), g.nz, quiet);
    parallel_for(g.nz, [&](size_t i) {
      if (interrupted()) { stopped = true; return; }
      model_->evaluate_row(ctx, static_cast<int>(i), &(*rows)[i * g.nr]);
      progress.add(1);
    });
    progress.finish();
    return stopped;
  }

  // The bins times the beam power, each checked finite and non-negative.
  void write_channel(const std::vector<double>& rows, const PsiGrid& g, double power, std::vector<float>* psi) const {
    for (size_t k = 0; k < rows.size(); ++k) {
      const double v = rows[k] * power;
      if (!std::isfinite(v) || v < 0)
        throw std::runtime_error(fmt::format("psi {}: internal error: bin (z {}, r {}) = {} (not finite or negative)",
                                             model_->name(), k / g.nr, k % g.nr, v));
      (*psi)[k] = static_cast<float>(v);
    }
  }

  std::map<std::string, std::string> metadata(const PsiContext& ctx, const RunSettings& settings,
                                              const RunResult& res, const std::string& axis_warning) const {
    const Scene& scene = *ctx.scene;
    const PsiGrid& g = scene.psi;
    const double power = scene.beams[g.beam].power();
    const BeamParams& bp = ctx.params;
    std::map<std::string, std::string> meta = {
        {"scene", scene.effective.dump()},
        {"derived", scene.derived().dump()},
        {"seed", std::to_string(settings.seed)},
        {"tool", "narrowbeam psi"},
        {"method", model_->name()},
        {"method_version", model_->version()},
        {"code_version", kCodeVersion},
        {"wall_time_s", fmt::format("{:.6f}", res.preprocess_seconds + res.run_seconds)},
        {"preprocess_s", fmt::format("{:.6f}", res.preprocess_seconds)},
        {"samples", "1"},
        {"m2_variant", to_string(ctx.variant)},
        {"axis_samples", std::to_string(bp.z.size() - 1)},
        {"axis_length", fmt::format("{:.17g}", bp.length())},
        {"axis_interpolation_error", fmt::format("{:.3g}", axis_interpolation_error(bp))},
        {"axis_warning", axis_warning},
        {"psi_threshold", fmt::format("{:.17g}", bp.psi_th)},
        {"phase_B", fmt::format("{:.17g}", ctx.axis.B)},
        {"phase_B_source", scene.phase->name() == "gaussian" ? "exact" : "equivalent_B = (1 - g) / 2"},
        {"grid", psi_grid_json(g).dump()},
        {"moments", psi_moments_json(bp, g, power).dump()},
        {"units", "psi: scattered fluence averaged over the bin, W/m^2 for the beam's power"},
        {"accuracy", model_->accuracy()},
        {"geometry", scene.has_geometry() ? "ignored: the models describe a beam in a free medium, as photon_count does"
                                          : "none"},
        {"interrupted", res.interrupted ? "true" : "false"}};
    if (axis_warning.empty()) meta.erase("axis_warning");  // EXR drops empty attributes
    return meta;
  }

  std::unique_ptr<PsiModel> model_;
};

}  // namespace

std::unique_ptr<bs::Method> make_psi_method(const std::string& model) {
  return std::make_unique<PsiMethod>(make_psi_model(model));
}

}  // namespace bs::nb
