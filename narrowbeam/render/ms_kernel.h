#pragma once
// The two integrands of the proposed adaptive march evaluated four nodes at a
// time with AVX2 + FMA (ms_kernel_avx2.cpp), and the runtime check that picks
// them:
//  * the Psi term (ProposedBeam::ms_local: homogeneous medium, "transport"
//    P_MS, camera transmittance included);
//  * the single term in the equiangular angle (SingleScatter::
//    homogeneous_integrand times dt/dtheta: homogeneous medium, no surfaces,
//    Gaussian beam lobe and phase function, beam cone narrower than a hemisphere).
//
// Plain data only: the AVX2 translation unit is compiled with -mavx2 -mfma
// and must share no inline function or template with the scalar code (the
// linker keeps one copy of each, and an AVX2 copy would run on CPUs without
// AVX2), so this header includes nothing but <cstdint>.
//
// Conventions as proposed_beam.h: the ray o + t d is given in the beam frame
// (origin at the source, z along the axis), t in length units from the
// camera; f is W/(m^2 sr) per length.
#include <cstdint>

namespace bs::nb {

struct MsKernelData {
  // Axis table, one 8-double record per interval k (laid out for the gathers:
  // one 64-byte line per lane): {zeta_k, alpha_k, beta_k, zeta_k+1, alpha_k+1, beta_k+1, 0, 0}.
  const double* axis = nullptr;
  int intervals = 0;        // n_nodes - 1 >= 1
  double inv_dz = 0;        // 1 / axis step, 1/length
  double axis_length = 0;   // Psi is 0 beyond it, length
  double sigma_s_power_rho = 0;  // sigma_s rho0 * beam power, W/length
  double sigma_t_rho = 0;   // camera transmittance exp(-sigma_t_rho t), 1/length
  double ms_factor = 0;     // l = ms_factor * zeta_path (ms_phase.h)
  const double* tail = nullptr;  // GaussTail coefficients, 8 doubles per piece (6 and 2 of padding)
  int tail_pieces = 0;
  double tail_inv_h = 0, tail_xmax = 0;
  const double* norm = nullptr;  // MsPhase u / N(u) table on a grid in u^(1/4)
  int norm_size = 0;
  double u_min = 0;
};

// f(t_i) and the distance r_i to the axis for i < n (n a multiple of 4).
// Lanes the vector form does not cover (x = r / (sqrt 2 beta) beyond the
// GaussTail table, r beta z outside [1e-250, 1e250], alpha or beta <= 0)
// get special[i] = 1 and must be evaluated by the scalar code; the others
// agree with ms_local to rounding (tests/narrowbeam/test_render_vector.cpp).
void ms_nodes_avx2(const MsKernelData& k, const double o[3], const double d[3], const double* t, int n,
                   double* f, double* r, uint8_t* special);

struct SingleKernelData {
  double sigma_t_rho = 0;  // 1/length
  double c = 0;            // sigma_s rho0 * lobe_c * phase_c, W/(sr^2 length) (single_scatter.h)
  double lobe_k = 0, phase_k = 0;  // I ~ exp(-lobe_k psi^2), p ~ exp(-phase_k theta^2), 1/rad^2
  double cos_cone = 0;     // cos psi_c > 0: nothing is marched outside the beam cone
};

// For the equiangular nodes theta_i (|theta_i| < pi/2) of the ray o + t d
// with foot point delta and source distance h (core/physics/equiangular.h):
// g[i] = w[i] dt/dtheta f(t(theta_i)), t = delta + h tan(theta), the summand
// of ProposedBeam::render's single term; n a multiple of 4.
void single_nodes_avx2(const SingleKernelData& k, const double o[3], const double d[3], double delta, double h,
                       const double* theta, const double* w, int n, double* g);

// True when this CPU runs AVX2 and FMA (checked once).
bool cpu_has_avx2_fma();

// Test hooks: the vector exp and atan2 (y >= 0) on n values (n a multiple of 4),
// exp for x <= 0 (x < -708 gives 0).
void exp_avx2(const double* x, double* y, int n);
void angle_atan2_avx2(const double* y, const double* x, double* out, int n);
void tan_avx2(const double* x, double* y, int n);  // |x| < pi/2
// asinh, |x| <= 2^1000, ~3 ulp: the march's per-ray set-up takes its three asinh
// (the asinh variable's ends, the subtracted 1/r part) in one call.
void asinh_avx2(const double* x, double* y, int n);

}  // namespace bs::nb
