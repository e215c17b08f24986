#pragma once
// The narrow-beam image renderers (paper section 3.2 and section 4), each a
// bs::Method (core/estimator.h) with produces_psi() == false:
//   "single"   deterministic ray marching of single scattering (Eq. 56 without I_d),
//   "direct"   Eq. 15 evaluated at the camera + single scattering (render_direct.cpp),
//   "proposed" Eq. 56: single scattering + sigma_s P_MS Psi inside the boundary tube.
// Output channels (width x height of the scene camera, radiance W/(m^2 sr) for
// the scene's beam powers, all beams summed):
//   "medium"        light whose last scattering was in the medium (what compare scores),
//   "single"        its single-scattering part,
//   "multiple"      its multiple-scattering part (I_d term; 0 for "single"),
//   "tube_fraction" (proposed) marched length / untruncated length of the view ray.
// Pixels are point-sampled at their centres (the paper's scheme), except the
// single scattering of pencil beams, a pixel-footprint mean (pencil_splat.h).
#include <memory>
#include <string>
#include <vector>

#include "core/estimator.h"

namespace bs::nb {

// Throws InputError for an unknown name.
std::unique_ptr<bs::Method> make_render_method(const std::string& method);
std::vector<std::string> render_method_names();  // {"single", "direct", "proposed"}

}  // namespace bs::nb
