#pragma once
// photon_count as a bs::Method (core/estimator.h), for compare and the tests:
// name "photon_count", a Psi method with .var channels. RunSettings.samples is
// the number of photons (0 = 1,000,000); time_limit stops between batch waves.
// The output Image is photon_output.h's: channels psi, order1..order4plus,
// direct (+ .var), meta "grid", "moments", "totals" (JSON strings) beside the
// common keys of core/estimator.h. With `tallies` (photon_count.h) only those
// are scored and written (meta "tallies"), and version() gains " tally=<names>"
// so that compare's cache keys tell reduced outputs from full ones.
#include <memory>

#include "core/estimator.h"
#include "photon_count.h"

namespace bs::pc {

std::unique_ptr<bs::Method> make_photon_count_method(const Tallies& tallies = Tallies{});

}  // namespace bs::pc
