#pragma once
// The three Psi models under test (issue 5), one per file behind one interface:
//   proposed  psi_proposed.cpp  heuristic Psi = alpha / r G(r / beta) (Eqs. 27-29 corrected)
//   direct    psi_direct.cpp    Eq. 15 integrated over s: a mixture over z' of 2-D Gaussians
//   single    psi_single.cpp    exact fluence of once-scattered light (3-D, the scene's phase
//                               function and beam lobe), what photon counting's order-1 tally estimates
// Output (core/estimator.h, Psi methods): width nr, height nz, row i = z bin i,
// column j = r bin j; channel "psi" = scattered fluence averaged over the bin's
// volume z in [i dz, (i+1) dz], r in [j dr, (j+1) dr] (W/m^2 for the beam's power),
// the layout of photon_count's "psi". Every model is deterministic.
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "core/estimator.h"
#include "theory/beam_params.h"

namespace bs::nb {

// What a model may use; built once per run by the Method wrapper (psi_method.cpp).
struct PsiContext {
  const Scene* scene = nullptr;
  AxisMedium axis;    // the medium along scene.psi.beam
  BeamParams params;  // pre-processed beam parameters (axis covering the grid)
  M2Variant variant = M2Variant::Paper;
};

class PsiModel {
 public:
  // name and version as the Method's; accuracy: the statement recorded in the output metadata.
  PsiModel(std::string name, std::string version, std::string accuracy)
      : name_(std::move(name)), version_(std::move(version)), accuracy_(std::move(accuracy)) {}
  virtual ~PsiModel() = default;
  const std::string& name() const { return name_; }
  const std::string& version() const { return version_; }
  const std::string& accuracy() const { return accuracy_; }
  // Throws InputError for scenes the model cannot handle (before any work).
  virtual void validate(const Scene& scene) const { (void)scene; }
  // Bin averages of row i (z bin i), per unit beam power, into row[0 .. nr).
  // Called concurrently for different rows: must not modify the model.
  virtual void evaluate_row(const PsiContext& ctx, int i, double* row) const = 0;

 private:
  std::string name_, version_, accuracy_;
};

std::unique_ptr<PsiModel> make_proposed_model();
std::unique_ptr<PsiModel> make_direct_model();
std::unique_ptr<PsiModel> make_single_model();
std::unique_ptr<PsiModel> make_psi_model(const std::string& model);  // throws InputError for unknown names

// A PsiModel wrapped as a bs::Method (produces_psi() = true, deterministic()).
// Metadata: the core keys plus m2_variant, axis_samples, axis_length, grid, accuracy.
std::unique_ptr<bs::Method> make_psi_method(const std::string& model);

// JSON documents stored as Image::meta "grid" and "moments" (photon_count's
// layout: moments at the planes z_i = i dz, i = 0..nz, for the beam's power).
nlohmann::json psi_grid_json(const PsiGrid& g);
nlohmann::json psi_moments_json(const BeamParams& bp, const PsiGrid& g, double power);

// The model names, in the order the paper's Fig. 3 shows them.
const std::vector<std::string>& psi_model_names();

}  // namespace bs::nb
