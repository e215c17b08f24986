#pragma once
// Ray-quadric helpers for the boundary tube and the beam cone.
namespace bs::nb {

// Roots of A t^2 + B t + C = 0 in ascending order; returns how many (0, 1, 2).
int solve_quadratic(double A, double B, double C, double* r0, double* r1);
// Hull of { t in [s0, s1] : A t^2 + B t + C <= 0 } (s0, s1 finite); false if empty.
bool quadratic_nonpositive(double A, double B, double C, double s0, double s1, double* lo, double* hi);

}  // namespace bs::nb
