#include "render/fast_math.h"

#include "render/ms_kernel.h"

namespace bs::nb {

GaussTail::GaussTail() : coef_(6 * static_cast<size_t>(kPieces)) {
  // E = exp(x^2) erfc(x) / 2, E' = 2 x E - 1/sqrt(pi), E'' = 2 E + 2 x E'.
  const double h = kXmax / kPieces, inv_sqrt_pi = std::numbers::inv_sqrtpi;
  const auto knot = [&](int i, double* y, double* d, double* s) {
    const double x = i * h;
    *y = 0.5 * std::exp(x * x) * std::erfc(x);
    const double e1 = 2 * x * *y - inv_sqrt_pi;
    *d = h * e1;
    *s = h * h * (2 * *y + 2 * x * e1);
  };
  double y0, d0, s0;
  knot(0, &y0, &d0, &s0);
  for (int i = 0; i < kPieces; ++i) {
    double y1, d1, s1;
    knot(i + 1, &y1, &d1, &s1);
    // Quintic Hermite on f in [0, 1] matching value, slope and curvature at both ends.
    const double A = y1 - y0 - d0 - 0.5 * s0, B = d1 - d0 - s0, C = s1 - s0;
    double* c = &coef_[6 * static_cast<size_t>(i)];
    c[0] = y0;
    c[1] = d0;
    c[2] = 0.5 * s0;
    c[3] = 10 * A - 4 * B + 0.5 * C;
    c[4] = -15 * A + 7 * B - C;
    c[5] = 6 * A - 3 * B + 0.5 * C;
    y0 = y1;
    d0 = d1;
    s0 = s1;
  }
}

ExpTable::ExpTable() {
  for (int j = 0; j < 128; ++j) t[j] = static_cast<double>(std::exp2(static_cast<long double>(j) / 128.0L));
}

const ExpTable kExpTable;

// Declared in ms_kernel.h; defined here, in a file compiled for the baseline
// x86-64, so that the check itself runs on any CPU (false where the kernel
// is not built).
bool cpu_has_avx2_fma() {
#if defined(BS_NB_HAVE_AVX2_KERNEL)
  static const bool ok = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  return ok;
#else
  return false;
#endif
}

const GaussTail& gauss_tail() {
  static const GaussTail table;
  return table;
}

}  // namespace bs::nb
