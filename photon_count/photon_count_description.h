#pragma once
// Photon counting as compare sees it (core/method_description.h): Psi,
// budget photons (RunSettings::samples, 10^6 by default, at most the
// photon_count tool's --photons limit), never reads the camera and
// narrowbeam blocks, no options. A results row scores the psi channel alone
// (compare/metrics.h), so the other tallies (orders, direct, moments: about
// 17% of the run) are left out. Header-only: photon_count's library lists
// its sources and this adds none.
#include "core/method_description.h"
#include "photon_count/photon_count_method.h"

namespace bs::pc {

inline MethodDescription photon_count_description() {
  auto make = [](const nlohmann::json&) {
    return std::shared_ptr<const Method>(make_photon_count_method(Tallies::parse("psi")));
  };
  // 10^11 photons: photon_count --photons refuses more.
  return {"photon_count", {{"psi", "photons", "", 1000000, 100000000000, {"camera", "narrowbeam"}, make}}, nullptr};
}

}  // namespace bs::pc
