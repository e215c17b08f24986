#pragma once
// Cheaper forms of the functions the ray marcher calls at every node
// (profiled on the paper-like scene: glibc's atan2 and erfc alone were 30% of
// the render). All are accurate far below the float precision of the output
// images (tests/narrowbeam/test_render_proposed.cpp, "fast_math"):
//  * angle_atan2(y, x) (y >= 0) and fast_atan2(y, x): atan2 from Cephes'
//    rational atan, max error ~2 ulp (glibc's atan2 is correctly rounded and
//    pays for it with slow paths);
//  * fast_exp, fast_expm1: inline exp (2^(k/128) table, degree-5 polynomial)
//    and Cephes' rational expm1, ~1-2 ulp; inline so that no call splits the
//    arithmetic around them;
//  * GaussTail: G(x) = erfc(x) / 2 = exp(-x^2) E(x), x >= 0, with
//    E(x) = erfcx(x) / 2 smooth and slowly varying, so it is tabulated as
//    quintic Hermite pieces (exact value, first and second derivative at the
//    knots) on a uniform grid over [0, 8]; the caller folds exp(-x^2) into the
//    one exp it already evaluates. Max relative error of E 4e-14.
#include <bit>
#include <cmath>
#include <cstdint>
#include <vector>

#include "core/util/math.h"

namespace bs::nb {

// atan(a) for 0 <= a <= 1 (Cephes atan.c: one range split at 0.66, rational P/Q in a^2).
inline double atan_unit(double a) {
  constexpr double P0 = -8.750608600031904122785e-1, P1 = -1.615753718733365076637e1,
                   P2 = -7.500855792314704667340e1, P3 = -1.228866684490136173410e2,
                   P4 = -6.485021904942025371773e1;
  constexpr double Q0 = 2.485846490142306297962e1, Q1 = 1.650270098316988542046e2,
                   Q2 = 4.328810604912902668951e2, Q3 = 4.853903996359136964868e2,
                   Q4 = 1.945506571482613964425e2;
  constexpr double kMoreBits = 6.123233995736765886130e-17;  // pi/4 - double(pi/4)
  double base = 0, x = a, extra = 0;
  if (a > 0.66) {  // atan(a) = pi/4 + atan((a - 1) / (a + 1))
    base = 0.25 * kPi;
    x = (a - 1.0) / (a + 1.0);
    extra = 0.5 * kMoreBits;
  }
  const double z = x * x;
  const double p = (((P0 * z + P1) * z + P2) * z + P3) * z + P4;
  const double q = ((((z + Q0) * z + Q1) * z + Q2) * z + Q3) * z + Q4;
  return base + (x + x * z * p / q + extra);
}

// atan2(y, x) for y >= 0 (angles in [0, pi]): the angle of a vector whose
// second component is a length. Same values as std::atan2 to ~2 ulp, including
// y = 0 (0 or pi by the sign of x).
inline double angle_atan2(double y, double x) {
  const double ax = std::abs(x);
  double a;
  if (y <= ax) {
    if (!(ax > 0)) return std::signbit(x) ? kPi : 0.0;  // y = x = 0
    a = atan_unit(y / ax);
  } else {
    a = 0.5 * kPi - atan_unit(ax / y);
  }
  return std::signbit(x) ? kPi - a : a;
}

// atan2(y, x) for any y (angles in [-pi, pi]), as std::atan2 to ~2 ulp.
inline double fast_atan2(double y, double x) { return std::copysign(angle_atan2(std::abs(y), x), y); }

// exp(x) inline: x = (k + r / (ln 2 / 128)) ln 2 / 128, exp(x) = 2^(k / 128) exp(r)
// with 2^(j / 128) from a table and exp(r), |r| <= ln 2 / 256, by its degree-5
// Taylor polynomial (truncation < 1e-18), as glibc does; the inline form
// saves the call and lets the compiler overlap it with the neighbouring
// arithmetic. Max error ~1 ulp; |x| > 708 and NaN go to std::exp.
struct ExpTable {
  double t[128];  // 2^(j / 128)
  ExpTable();
};
extern const ExpTable kExpTable;  // initialised before main (no guard per call)
inline double fast_exp(double x) {
  if (!(std::abs(x) <= 708.0)) return std::exp(x);
  constexpr double kInvLn2N = 128.0 / std::numbers::ln2;
  constexpr double kLn2HiN = 0x1.62e42fefa0000p-8;   // ln 2 / 128, high 32 bits: k * kLn2HiN is exact
  constexpr double kLn2LoN = 0x1.cf79abc9e3b3ap-47;  // ln 2 / 128 - kLn2HiN
  constexpr double kShift = 0x1.8p52;  // adding it rounds to an integer (round-to-nearest)
  const double kd = (x * kInvLn2N + kShift) - kShift;
  const long k = static_cast<long>(kd);
  const double r = (x - kd * kLn2HiN) - kd * kLn2LoN;
  const double r2 = r * r;  // Estrin: r + r^2 [(1/2 + r/6) + r^2 ((1/24 + r/120) + r^2/720)]
  const double p = r + r2 * ((0.5 + r * (1.0 / 6)) + r2 * ((1.0 / 24 + r * (1.0 / 120)) + r2 * (1.0 / 720)));
  const double scale = kExpTable.t[k & 127] * std::bit_cast<double>(static_cast<uint64_t>((k >> 7) + 1023) << 52);
  return scale + scale * p;
}

// expm1(x) inline (Cephes expm1.c): for |x| <= 1/2 the rational form
// 2 R / (Q - R), R = x P(x^2), max error ~2 ulp; beyond it exp(x) - 1 loses
// at most 2 ulp relative (|expm1| >= 0.39 there).
inline double fast_expm1(double x) {
  if (!(std::abs(x) <= 0.5)) return fast_exp(x) - 1.0;
  const double xx = x * x;
  const double r = x * ((1.2617719307481059087798e-4 * xx + 3.0299440770744196129956e-2) * xx +
                        9.9999999999999999991025e-1);
  const double q = ((3.0019850513866445504159e-6 * xx + 2.5244834034968410419224e-3) * xx +
                    2.2726554820815502876593e-1) * xx + 2.0000000000000000000897e0;
  const double e = r / (q - r);
  return e + e;
}

// G(x) = erfc(x) / 2 split as exp(-x^2) E(x) (see the header comment).
class GaussTail {
 public:
  static constexpr double kXmax = 8.0;  // beyond it: E from std::erfc (G < 6e-30 there)
  static constexpr int kPieces = 512;
  static constexpr double kInvH = kPieces / kXmax;
  GaussTail();
  // E(x) = exp(x^2) erfc(x) / 2 for 0 <= x <= kXmax.
  double scaled(double x) const {
    const double u = x * kInvH;
    const int i = std::min(static_cast<int>(u), kPieces - 1);
    const double f = u - i;
    const double* c = &coef_[6 * static_cast<size_t>(i)];
    // Estrin's scheme: shorter dependency chain than Horner (this sits on the critical path).
    const double f2 = f * f;
    return (c[0] + c[1] * f) + f2 * ((c[2] + c[3] * f) + f2 * (c[4] + c[5] * f));
  }
  // G(x) for any x >= 0 (reference path: std::erfc beyond kXmax).
  double operator()(double x) const { return x <= kXmax ? std::exp(-x * x) * scaled(x) : 0.5 * std::erfc(x); }

  const double* coefficients() const { return coef_.data(); }  // 6 per piece (for the vector march)

 private:
  std::vector<double> coef_;  // 6 per piece: polynomial in the local coordinate f in [0, 1]
};

// One shared table (built once, thread-safe static initialisation).
const GaussTail& gauss_tail();

}  // namespace bs::nb
