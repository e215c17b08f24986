#pragma once
// The path tracer as compare sees it (core/method_description.h): images,
// budget spp (RunSettings::samples, 64 by default, at most the pathtracer
// tool's --spp limit), never reads the psi and narrowbeam blocks, and takes
// every option of pathtracer/options_json.h.
#include "core/method_description.h"

namespace bs::pt {

MethodDescription pathtracer_description();

}  // namespace bs::pt
