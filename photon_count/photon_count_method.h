#pragma once
// photon_count as a bs::Method (core/estimator.h), for compare and the tests:
// name "photon_count", a Psi method with .var channels. RunSettings.samples is
// the number of photons (0 = 1,000,000); time_limit stops between batch waves.
// The output Image is photon_output.h's: channels psi, order1..order4plus,
// direct (+ .var), meta "grid", "moments", "totals" (JSON strings) beside the
// common keys of core/estimator.h.
#include <memory>

#include "core/estimator.h"

namespace bs::pc {

std::unique_ptr<bs::Method> make_photon_count_method();

}  // namespace bs::pc
