#include "core/physics/phase.h"

namespace bs {

std::unique_ptr<PhaseFunction> make_gaussian_phase(double B) { return std::make_unique<GaussianPhase>(B); }

}  // namespace bs
