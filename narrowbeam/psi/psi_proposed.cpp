// `proposed`: the heuristic distribution function (Eqs. 27-29 as corrected in
// docs/paper-notes.md), Psi = alpha(z) / r * G(r / beta(z)), beta^2 = (3/2) M2/M0,
// alpha = M0 / (sqrt(2 pi) beta). Bin average = (1/dz) int over the z bin of
// the exact annulus average (psi_heuristic_annulus: the 1/r singularity is
// integrated, never sampled); alpha, beta come from the pre-processed table
// (linear between axis samples), the z integral is adaptive Gauss-Kronrod.
#include <cmath>

#include "core/util/quadrature.h"
#include "psi_model.h"
#include "theory/heuristic.h"

namespace bs::nb {
namespace {

constexpr double kRelTol = 1e-7;

class ProposedModel final : public PsiModel {
 public:
  ProposedModel()
      : PsiModel("proposed", "1",
                 "exact annulus average in r; z average by adaptive Gauss-Kronrod to 1e-7 relative; alpha, beta "
                 "interpolated linearly between axis samples (second order in the axis step)") {}
  void evaluate_row(const PsiContext& ctx, int i, double* row) const override {
    const PsiGrid& g = ctx.scene->psi;
    const double z0 = i * g.dz(), z1 = (i + 1) * g.dz();
    for (int j = 0; j < g.nr; ++j) {
      const double r0 = j * g.dr(), r1 = (j + 1) * g.dr();
      auto f = [&](double z) {
        const auto p = ctx.params.at(z);
        return psi_heuristic_annulus(p.alpha, p.beta, r0, r1);
      };
      row[j] = integrate(f, z0, z1, kRelTol, 1e-300, 200).value / (z1 - z0);
    }
  }
};

}  // namespace

std::unique_ptr<PsiModel> make_proposed_model() { return std::make_unique<ProposedModel>(); }

}  // namespace bs::nb
