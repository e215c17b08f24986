#pragma once
// Ray-quadric helpers for the boundary tube and the beam cone. Inline: each
// view ray calls them several times (the tube's cull and frustum segments,
// the cone), and as out-of-line calls they were ~7% of the proposed render.
#include <algorithm>
#include <cmath>
#include <utility>

#include "core/util/math.h"

namespace bs::nb {

// Roots of A t^2 + B t + C = 0 (ascending); returns their number (0, 1 or 2).
inline int solve_quadratic(double A, double B, double C, double* r0, double* r1) {
  if (std::abs(A) < 1e-300) {
    if (B == 0) return 0;
    *r0 = *r1 = -C / B;
    return 1;
  }
  const double disc = B * B - 4 * A * C;
  if (disc < 0) return 0;
  const double q = -0.5 * (B + std::copysign(std::sqrt(disc), B));
  double a = q / A, b = q != 0 ? C / q : a;
  if (a > b) std::swap(a, b);
  *r0 = a;
  *r1 = b;
  return 2;
}

// Hull of { t in [s0, s1] : A t^2 + B t + C <= 0 }; false if empty.
inline bool quadratic_nonpositive(double A, double B, double C, double s0, double s1, double* lo, double* hi) {
  double a = kInf, b = -kInf;
  const auto add = [&](double x0, double x1) {
    x0 = std::max(x0, s0);
    x1 = std::min(x1, s1);
    if (x1 >= x0) {
      a = std::min(a, x0);
      b = std::max(b, x1);
    }
  };
  const double scale = std::abs(A) * (s1 - s0) * (s1 - s0) + std::abs(B) * (s1 - s0);
  if (std::abs(A) <= 1e-14 * scale || A == 0) {
    if (B > 0) add(s0, -C / B);
    else if (B < 0) add(-C / B, s1);
    else if (C <= 0) add(s0, s1);
  } else {
    double r0, r1;
    const int nr = solve_quadratic(A, B, C, &r0, &r1);
    if (A > 0) {
      if (nr == 2) add(r0, r1);
    } else if (nr == 2) {
      add(s0, r0);
      add(r1, s1);
    } else {
      add(s0, s1);
    }
  }
  if (!(b > a)) return false;
  *lo = a;
  *hi = b;
  return true;
}

}  // namespace bs::nb
