#pragma once
// Constructors of the three renderers (one file each), used by renderer.cpp.
#include <memory>

#include "core/estimator.h"

namespace bs::nb {
inline constexpr double kSingleRelTol = 1e-7;  // relative tolerance of the single-scattering quadrature
std::unique_ptr<Method> make_single_method();
std::unique_ptr<Method> make_direct_method();
// vector = false: the scalar march throughout (RenderOptions::vector), the
// code path before the vector kernel, kept for side-by-side benchmarks and tests.
std::unique_ptr<Method> make_proposed_method(bool vector = true);
}  // namespace bs::nb
