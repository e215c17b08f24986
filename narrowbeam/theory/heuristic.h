#pragma once
// The heuristic distribution function Psi = alpha / r G(r / beta) (Eqs. 25,
// 27 and 55, corrected in docs/paper-notes.md; implemented in heuristic.cpp).
// Lengths in the scene's unit, Psi per unit beam power; alpha and beta come
// from the moment condition (beam_params.h).

namespace bs::nb {

// Smallest r with psi_heuristic(alpha, beta, r) <= psi_th (Eq. 55; Psi falls
// monotonically in r). 0 if alpha = 0, +inf if psi_th <= 0.
double r_threshold(double alpha, double beta, double psi_th);
// The same root, Newton started from x_guess = r_th / beta of a neighbouring sample (0 = no guess).
double r_threshold_from(double alpha, double beta, double psi_th, double x_guess);
// log G(x), finite for every x >= 0 (G underflows near x = 38).
double log_G(double x);

// G(x) = erfc(x / sqrt 2) / 2 (Eq. 25 corrected).
double G(double x);
// Heuristic Psi at radius r (Eq. 27): alpha / r * G(r / beta), per unit power.
double psi_heuristic(double alpha, double beta, double r);
// Average of the heuristic Psi over the annulus r in [r0, r1] (area-weighted),
// integrating the 1/r singularity exactly.
double psi_heuristic_annulus(double alpha, double beta, double r0, double r1);

}  // namespace bs::nb
