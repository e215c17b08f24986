#pragma once
// Known limits of Psi methods (channel "psi", fluence per unit beam power)
// checked by test_extreme_narrowbeam_psi.cpp and test_extreme_photon_count.cpp.
#include "extreme_cases.h"

namespace bs::extreme {

// Psi methods ignore the camera: its cases add nothing there.
inline std::vector<Case> psi_cases() {
  std::vector<Case> out;
  for (Case& c : all_cases()) {
    bool camera_only = true;
    for (const std::string& s : c.sets) camera_only = camera_only && s.rfind("camera.", 0) == 0;
    if (!camera_only) out.push_back(std::move(c));
  }
  return out;
}

inline void check_psi_zero_limits(const Case& c, const Image& out) {
  if (c.name == "albedo=0" || c.name == "zero density everywhere") {
    INFO("no scattering: no scattered fluence");
    CHECK(channel_max(out, "psi") == 0.0);
  }
}

}  // namespace bs::extreme
