#pragma once
// Constructors of the three renderers (one file each), used by renderer.cpp.
#include <memory>

#include "core/estimator.h"

namespace bs::nb {
inline constexpr double kSingleRelTol = 1e-7;  // relative tolerance of the single-scattering quadrature
std::unique_ptr<Method> make_single_method();
std::unique_ptr<Method> make_direct_method();
std::unique_ptr<Method> make_proposed_method();
}  // namespace bs::nb
