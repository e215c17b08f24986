// AVX2 + FMA form of ProposedBeam::ms_local (ms_kernel.h), four nodes per
// vector. Compiled with -mavx2 -mfma (narrowbeam/CMakeLists.txt) and called
// only after cpu_has_avx2_fma(). Uses intrinsics and nothing from the
// project's or the standard library's inline code (see ms_kernel.h).
//
// The arithmetic follows the scalar code step by step (same formulas, same
// tables, same order), so the two differ only by rounding: FMA contraction
// and the vector exp/atan/tan below, each within a few ulp of the scalar forms.
// Table lookups are two 4-double loads per lane and a transpose (records of
// 8 doubles, ms_kernel.h); gathers are slow on the AMD cores this runs on.
#include <immintrin.h>

#include "render/ms_kernel.h"

namespace bs::nb {
namespace {

inline __m256d set1(double x) { return _mm256_set1_pd(x); }
inline __m256d blend(__m256d a, __m256d b, __m256d mask) { return _mm256_blendv_pd(a, b, mask); }  // mask ? b : a

// exp(x) for x <= 0: x = k ln 2 + r, |r| <= ln 2 / 2, exp(r) by its Taylor
// polynomial to degree 13 (truncation < 5e-18 relative), 2^k built in the
// exponent bits. No table: a gather costs more than the six extra FMAs.
// x < -708 gives 0 (fast_exp returns std::exp there, below 3.3e-308).
inline __m256d exp_pd(__m256d x) {
  const __m256d tiny = _mm256_cmp_pd(x, set1(-708.0), _CMP_LT_OQ);
  x = _mm256_max_pd(x, set1(-708.0));
  const __m256d kd = _mm256_round_pd(_mm256_mul_pd(x, set1(1.44269504088896340736)),
                                     _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
  // ln 2 in two parts (the high one with 32 bits: k * high is exact).
  const __m256d r = _mm256_fnmadd_pd(kd, set1(0x1.cf79abc9e3b3ap-40), _mm256_fnmadd_pd(kd, set1(0x1.62e42fefa0000p-1), x));
  // 1 + r + r^2/2! + ... + r^13/13! (Horner; the coefficients are 1/n!).
  __m256d p = set1(1.0 / 6227020800.0);
  p = _mm256_fmadd_pd(p, r, set1(1.0 / 479001600.0));
  p = _mm256_fmadd_pd(p, r, set1(1.0 / 39916800.0));
  p = _mm256_fmadd_pd(p, r, set1(1.0 / 3628800.0));
  p = _mm256_fmadd_pd(p, r, set1(1.0 / 362880.0));
  p = _mm256_fmadd_pd(p, r, set1(1.0 / 40320.0));
  p = _mm256_fmadd_pd(p, r, set1(1.0 / 5040.0));
  p = _mm256_fmadd_pd(p, r, set1(1.0 / 720.0));
  p = _mm256_fmadd_pd(p, r, set1(1.0 / 120.0));
  p = _mm256_fmadd_pd(p, r, set1(1.0 / 24.0));
  p = _mm256_fmadd_pd(p, r, set1(1.0 / 6.0));
  p = _mm256_fmadd_pd(p, r, set1(0.5));
  p = _mm256_fmadd_pd(p, r * r, r);  // r + r^2 (1/2 + ...), then + 1 below
  const __m128i k = _mm256_cvtpd_epi32(kd);
  const __m256i e = _mm256_slli_epi64(_mm256_cvtepi32_epi64(_mm_add_epi32(k, _mm_set1_epi32(1023))), 52);
  const __m256d scale = _mm256_castsi256_pd(e);
  return _mm256_andnot_pd(tiny, _mm256_fmadd_pd(scale, p, scale));
}

// log1p(y) for y >= 0 (finite) as fdlibm reduces it: 1 + y = 2^k m with
// m in [sqrt(1/2), sqrt(2)) from the exponent bits (the rounding of 1 + y
// carried as c), log(m) = 2 atanh(s), s = (m - 1) / (m + 1), |s| <= 0.172, by
// its odd series to s^19 (truncation < 3e-17 relative). y < sqrt(2) - 1 is
// not reduced (s = y / (2 + y)). Max error ~2 ulp.
inline __m256d log1p_pd(__m256d y) {
  const __m256d small = _mm256_cmp_pd(y, set1(0.41421356237309504880), _CMP_LT_OQ);
  const __m256d u = set1(1.0) + y;
  const __m256d c = _mm256_andnot_pd(small, (y - (u - set1(1.0))) / u);
  const __m256i bits = _mm256_castpd_si256(u);
  __m256i hx = _mm256_add_epi64(_mm256_srli_epi64(bits, 32), _mm256_set1_epi64x(0x3ff00000 - 0x3fe6a09e));
  const __m256i k = _mm256_sub_epi64(_mm256_srli_epi64(hx, 20), _mm256_set1_epi64x(0x3ff));  // 0 <= k <= 1024 here
  hx = _mm256_add_epi64(_mm256_and_si256(hx, _mm256_set1_epi64x(0x000fffff)), _mm256_set1_epi64x(0x3fe6a09e));
  const __m256d m = _mm256_castsi256_pd(
      _mm256_or_si256(_mm256_slli_epi64(hx, 32), _mm256_and_si256(bits, _mm256_set1_epi64x(0xffffffffLL))));
  // k as a double: k in the low mantissa bits of 2^52, minus 2^52.
  const __m256d kd = _mm256_andnot_pd(
      small, _mm256_castsi256_pd(_mm256_or_si256(k, _mm256_set1_epi64x(0x4330000000000000LL))) - set1(0x1p52));
  const __m256d f = blend(m - set1(1.0), y, small);  // m - 1 exact (Sterbenz)
  const __m256d s = f / (set1(2.0) + f), z = s * s;
  // 1 + z/3 + ... + z^9/19 (Estrin: a short dependency chain).
  const __m256d z2 = z * z, z4 = z2 * z2, z8 = z4 * z4;
  const __m256d p01 = _mm256_fmadd_pd(z, set1(1.0 / 3), set1(1.0)), p23 = _mm256_fmadd_pd(z, set1(1.0 / 7), set1(1.0 / 5));
  const __m256d p45 = _mm256_fmadd_pd(z, set1(1.0 / 11), set1(1.0 / 9)), p67 = _mm256_fmadd_pd(z, set1(1.0 / 15), set1(1.0 / 13));
  const __m256d p89 = _mm256_fmadd_pd(z, set1(1.0 / 19), set1(1.0 / 17));
  const __m256d p = _mm256_fmadd_pd(z8, p89, _mm256_fmadd_pd(z4, _mm256_fmadd_pd(z2, p67, p45), _mm256_fmadd_pd(z2, p23, p01)));
  // ln 2 in two parts (the high one ends in zero bits: k * high is exact).
  const __m256d lo = _mm256_fmadd_pd(kd, set1(1.90821492927058770002e-10), c);
  return _mm256_fmadd_pd(kd, set1(6.93147180369123816490e-01), _mm256_fmadd_pd(set1(2.0) * s, p, lo));
}

// asinh(x) for |x| <= 2^1000: asinh|x| = log1p(|x| + x^2 / (1 + sqrt(1 + x^2)))
// (glibc's form), for |x| > 2^28 log(2 |x|) = log1p(2 |x| - 1) (the rest,
// 1/(4 x^2), is below 2^-58 relative); |x| < 2^-28 is x. Max error ~3 ulp.
inline __m256d asinh_pd(__m256d x) {
  const __m256d sign = _mm256_and_pd(x, set1(-0.0)), a = _mm256_andnot_pd(set1(-0.0), x);
  const __m256d big = _mm256_cmp_pd(a, set1(0x1p28), _CMP_GT_OQ);
  const __m256d a2 = _mm256_andnot_pd(big, a * a);  // 0 for big a: no overflow
  const __m256d y = blend(a + a2 / (set1(1.0) + _mm256_sqrt_pd(set1(1.0) + a2)), _mm256_fmsub_pd(set1(2.0), a, set1(1.0)), big);
  const __m256d r = _mm256_or_pd(log1p_pd(y), sign);
  return blend(r, x, _mm256_cmp_pd(a, set1(0x1p-28), _CMP_LT_OQ));
}

// atan(a), 0 <= a <= 1: Cephes' split at 0.66 and rational P/Q, as atan_unit (fast_math.h).
inline __m256d atan_unit_pd(__m256d a) {
  const __m256d big = _mm256_cmp_pd(a, set1(0.66), _CMP_GT_OQ);
  const __m256d x = blend(a, _mm256_div_pd(a - set1(1.0), a + set1(1.0)), big);
  const __m256d base = _mm256_and_pd(big, set1(0.25 * 3.14159265358979323846));
  const __m256d extra = _mm256_and_pd(big, set1(0.5 * 6.123233995736765886130e-17));
  const __m256d z = x * x;
  __m256d p = _mm256_fmadd_pd(set1(-8.750608600031904122785e-1), z, set1(-1.615753718733365076637e1));
  p = _mm256_fmadd_pd(p, z, set1(-7.500855792314704667340e1));
  p = _mm256_fmadd_pd(p, z, set1(-1.228866684490136173410e2));
  p = _mm256_fmadd_pd(p, z, set1(-6.485021904942025371773e1));
  __m256d q = z + set1(2.485846490142306297962e1);
  q = _mm256_fmadd_pd(q, z, set1(1.650270098316988542046e2));
  q = _mm256_fmadd_pd(q, z, set1(4.328810604912902668951e2));
  q = _mm256_fmadd_pd(q, z, set1(4.853903996359136964868e2));
  q = _mm256_fmadd_pd(q, z, set1(1.945506571482613964425e2));
  return base + (_mm256_fmadd_pd(x * z, _mm256_div_pd(p, q), x) + extra);
}

// atan2(y, x) for y >= 0, as angle_atan2 (y = x = 0 gives 0 or pi by the sign of x).
inline __m256d angle_atan2_pd(__m256d y, __m256d x) {
  const __m256d sign = _mm256_and_pd(x, set1(-0.0));
  const __m256d ax = _mm256_andnot_pd(set1(-0.0), x);
  const __m256d swap = _mm256_cmp_pd(y, ax, _CMP_GT_OQ);
  const __m256d num = blend(y, ax, swap), den = blend(ax, y, swap);
  const __m256d ratio = _mm256_and_pd(_mm256_cmp_pd(den, _mm256_setzero_pd(), _CMP_GT_OQ), _mm256_div_pd(num, den));
  __m256d a = atan_unit_pd(ratio);
  a = blend(a, set1(0.5 * 3.14159265358979323846) - a, swap);
  return blend(a, set1(3.14159265358979323846) - a, _mm256_castsi256_pd(_mm256_cmpeq_epi64(
                                                        _mm256_castpd_si256(sign), _mm256_castpd_si256(set1(-0.0)))));
}

// The masked form with every lane on: the plain _mm256_i32gather_pd leaves its
// source operand undefined, which GCC 12 warns about.
// tan(x) for |x| < pi/2 (Cephes tan.c: reduction by pi/4 in three parts,
// rational P/Q in z^2 for |z| <= pi/4, -1/tan beyond pi/4).
inline __m256d tan_pd(__m256d x) {
  const __m256d sign = _mm256_and_pd(x, set1(-0.0));
  const __m256d ax = _mm256_andnot_pd(set1(-0.0), x);
  // j = floor(|x| / (pi/4)) rounded up to even: 0 or 2 here.
  const __m256d beyond = _mm256_cmp_pd(ax, set1(0.78539816339744830962), _CMP_GT_OQ);
  const __m256d y = _mm256_and_pd(beyond, set1(2.0));
  const __m256d z = _mm256_fnmadd_pd(y, set1(3.06161699786838294307e-17),
                                     _mm256_fnmadd_pd(y, set1(7.94662735614792836714e-9),
                                                      _mm256_fnmadd_pd(y, set1(7.853981554508209228515625e-1), ax)));
  const __m256d zz = z * z;
  const __m256d p = _mm256_fmadd_pd(_mm256_fmadd_pd(set1(-1.30936939181383777646e4), zz, set1(1.15351664838587416140e6)),
                                    zz, set1(-1.79565251976484877988e7));
  __m256d q = zz + set1(1.36812963470692954678e4);
  q = _mm256_fmadd_pd(q, zz, set1(-1.32089234440210967447e6));
  q = _mm256_fmadd_pd(q, zz, set1(2.50083801823357915839e7));
  q = _mm256_fmadd_pd(q, zz, set1(-5.38695755929454629881e7));
  __m256d t = _mm256_fmadd_pd(z * zz, _mm256_div_pd(p, q), z);
  t = blend(t, _mm256_div_pd(set1(-1.0), t), beyond);
  return _mm256_xor_pd(t, sign);
}

// Four records of 4 doubles (rows) to four columns: c[k] = {row0[k], .., row3[k]}.
inline void transpose(__m256d r0, __m256d r1, __m256d r2, __m256d r3, __m256d c[4]) {
  const __m256d t0 = _mm256_unpacklo_pd(r0, r1), t1 = _mm256_unpackhi_pd(r0, r1);
  const __m256d t2 = _mm256_unpacklo_pd(r2, r3), t3 = _mm256_unpackhi_pd(r2, r3);
  c[0] = _mm256_permute2f128_pd(t0, t2, 0x20);
  c[1] = _mm256_permute2f128_pd(t1, t3, 0x20);
  c[2] = _mm256_permute2f128_pd(t0, t2, 0x31);
  c[3] = _mm256_permute2f128_pd(t1, t3, 0x31);
}

// Columns 0..7 of the 8-double records at base + 8 index[j] (a table laid
// out for this: one record per lane, two loads each, no gather).
inline void load_records8(const double* base, __m128i index, __m256d c[8]) {
  alignas(16) int idx[4];
  _mm_store_si128(reinterpret_cast<__m128i*>(idx), index);
  const double *p0 = base + 8 * idx[0], *p1 = base + 8 * idx[1], *p2 = base + 8 * idx[2], *p3 = base + 8 * idx[3];
  transpose(_mm256_loadu_pd(p0), _mm256_loadu_pd(p1), _mm256_loadu_pd(p2), _mm256_loadu_pd(p3), c);
  transpose(_mm256_loadu_pd(p0 + 4), _mm256_loadu_pd(p1 + 4), _mm256_loadu_pd(p2 + 4), _mm256_loadu_pd(p3 + 4), c + 4);
}

inline __m256d gather(const double* base, __m128i index) {
  return _mm256_mask_i32gather_pd(_mm256_setzero_pd(), base, index, _mm256_castsi256_pd(_mm256_set1_epi64x(-1)), 8);
}

}  // namespace

void ms_nodes_avx2(const MsKernelData& k, const double o[3], const double d[3], const double* t, int n, double* f,
                   double* r_out, uint8_t* special) {
  const __m256d ox = set1(o[0]), oy = set1(o[1]), oz = set1(o[2]);
  const __m256d dx = set1(d[0]), dy = set1(d[1]), dz = set1(d[2]);
  const __m256d zero = _mm256_setzero_pd();
  for (int i = 0; i < n; i += 4) {
    const __m256d tt = _mm256_loadu_pd(t + i);
    const __m256d qx = _mm256_fmadd_pd(dx, tt, ox), qy = _mm256_fmadd_pd(dy, tt, oy), z = _mm256_fmadd_pd(dz, tt, oz);
    const __m256d r2 = _mm256_fmadd_pd(qy, qy, qx * qx);
    const __m256d rp = _mm256_sqrt_pd(r2);
    _mm256_storeu_pd(r_out + i, rp);
    const __m256d inside = _mm256_and_pd(_mm256_cmp_pd(z, zero, _CMP_GT_OQ),
                                         _mm256_cmp_pd(z, set1(k.axis_length), _CMP_LE_OQ));
    if (_mm256_movemask_pd(inside) == 0) {
      _mm256_storeu_pd(f + i, zero);
      for (int j = 0; j < 4; ++j) special[i + j] = 0;
      continue;
    }
    // Axis table: linear interpolation in interval kk (z outside (0, L] is masked at the end).
    const __m256d zi = _mm256_and_pd(inside, z);
    const __m256d u = zi * set1(k.inv_dz);
    const __m128i kk = _mm_min_epi32(_mm256_cvttpd_epi32(u), _mm_set1_epi32(k.intervals - 1));
    const __m256d fr = u - _mm256_cvtepi32_pd(kk);
    __m256d ax[8];
    load_records8(k.axis, kk, ax);
    const __m256d z0 = ax[0], a0 = ax[1], b0 = ax[2], z1 = ax[3], a1 = ax[4], b1 = ax[5];
    const __m256d zeta = _mm256_fmadd_pd(fr, z1 - z0, z0), alpha = _mm256_fmadd_pd(fr, a1 - a0, a0),
                  beta = _mm256_fmadd_pd(fr, b1 - b0, b0);
    const __m256d lit = _mm256_and_pd(inside, _mm256_and_pd(_mm256_cmp_pd(alpha, zero, _CMP_GT_OQ),
                                                            _mm256_cmp_pd(beta, zero, _CMP_GT_OQ)));
    const __m256d r = _mm256_max_pd(rp, beta * set1(1e-9));
    // 1/r, 1/beta, 1/z from one division.
    const __m256d rbz = r * beta * zi;
    const __m256d in_range = _mm256_and_pd(_mm256_cmp_pd(rbz, set1(1e-250), _CMP_GT_OQ),
                                           _mm256_cmp_pd(rbz, set1(1e250), _CMP_LT_OQ));
    const __m256d inv = _mm256_div_pd(set1(1.0), rbz);
    const __m256d inv_r = inv * (beta * zi), inv_beta = inv * (r * zi), inv_z = inv * (r * beta);
    const __m256d x = r * inv_beta * set1(0.70710678118654752440);
    const __m256d in_tail = _mm256_cmp_pd(x, set1(k.tail_xmax), _CMP_LE_OQ);
    // E(x) = erfcx(x) / 2: quintic piece (GaussTail::scaled).
    const __m256d xs = _mm256_and_pd(in_tail, x) * set1(k.tail_inv_h);
    const __m128i ti = _mm_min_epi32(_mm256_cvttpd_epi32(xs), _mm_set1_epi32(k.tail_pieces - 1));
    const __m256d tf = xs - _mm256_cvtepi32_pd(ti);
    __m256d tc[8];
    load_records8(k.tail, ti, tc);
    const __m256d c0 = tc[0], c1 = tc[1], c2 = tc[2], c3 = tc[3], c4 = tc[4], c5 = tc[5];
    const __m256d tf2 = tf * tf;
    const __m256d g_scaled = _mm256_fmadd_pd(
        tf2, _mm256_fmadd_pd(tf2, _mm256_fmadd_pd(c5, tf, c4), _mm256_fmadd_pd(c3, tf, c2)), _mm256_fmadd_pd(c1, tf, c0));
    const __m256d log_g = -(x * x);
    // P_MS about s_hat = (r_hat - r_z)/|..|, r_z = z/3 on the axis (ms_phase.h).
    const __m256d vz = zi * set1(2.0 / 3.0);
    const __m256d vlen = _mm256_sqrt_pd(_mm256_fmadd_pd(vz, vz, r2));
    const __m256d l = set1(k.ms_factor) * zeta * _mm256_fmadd_pd(zi, set1(1.0 / 3.0), vlen) * inv_z;
    const __m256d cx = _mm256_fmsub_pd(qy, dz, vz * dy), cy = _mm256_fmsub_pd(vz, dx, qx * dz),
                  cz = _mm256_fmsub_pd(qx, dy, qy * dx);
    const __m256d clen = _mm256_sqrt_pd(_mm256_fmadd_pd(cz, cz, _mm256_fmadd_pd(cy, cy, cx * cx)));
    const __m256d vd = _mm256_fmadd_pd(vz, dz, _mm256_fmadd_pd(qy, dy, qx * dx));
    const __m256d theta = angle_atan2_pd(clen, zero - vd);
    // u = 1 - exp(-l) and 1/u (ms_phase.cpp one_minus_exp): rational form for l <= 1/2.
    const __m256d xl = zero - l, xx = xl * xl;
    const __m256d rr = xl * _mm256_fmadd_pd(_mm256_fmadd_pd(set1(1.2617719307481059087798e-4), xx,
                                                            set1(3.0299440770744196129956e-2)),
                                            xx, set1(9.9999999999999999991025e-1));
    const __m256d qq = _mm256_fmadd_pd(
        _mm256_fmadd_pd(_mm256_fmadd_pd(set1(3.0019850513866445504159e-6), xx, set1(2.5244834034968410419224e-3)), xx,
                        set1(2.2726554820815502876593e-1)),
        xx, set1(2.0000000000000000000897e0));
    const __m256d qr = qq - rr, dinv = _mm256_div_pd(set1(1.0), qr * rr);
    __m256d um = set1(-2.0) * rr * rr * dinv, inv_um = set1(-0.5) * qr * qr * dinv;
    const __m256d ul = _mm256_min_pd(_mm256_max_pd(set1(1.0) - exp_pd(xl), set1(k.u_min)), set1(1.0));
    const __m256d large = _mm256_cmp_pd(l, set1(0.5), _CMP_GT_OQ);
    um = blend(um, ul, large);
    inv_um = blend(inv_um, _mm256_div_pd(set1(1.0), ul), large);
    const __m256d floor = _mm256_cmp_pd(um, set1(k.u_min), _CMP_LT_OQ);  // also l < u_min (NaN compares false: l = 0)
    const __m256d lo = _mm256_or_pd(floor, _mm256_cmp_pd(l, set1(k.u_min), _CMP_LT_OQ));
    um = blend(um, set1(k.u_min), lo);
    inv_um = blend(inv_um, set1(1.0 / k.u_min), lo);
    um = blend(set1(1.0), um, lit);  // lanes without light may hold NaN here: keep the gather index valid
    // 1 / N(u): linear interpolation in u^(1/4) (MsPhase::inv_norm).
    const __m256d xn = _mm256_sqrt_pd(_mm256_sqrt_pd(um)) * set1(k.norm_size - 1);
    const __m128i ni = _mm_min_epi32(_mm256_cvttpd_epi32(xn), _mm_set1_epi32(k.norm_size - 2));
    const __m256d nf = xn - _mm256_cvtepi32_pd(ni);
    const __m256d n0 = gather(k.norm, ni), n1 = gather(k.norm + 1, ni);
    const __m256d inv_norm = _mm256_fmadd_pd(n1, nf, n0 * (set1(1.0) - nf)) * inv_um;
    const __m256d c = set1(k.sigma_s_power_rho) * alpha * inv_r * g_scaled;
    const __m256d arg = _mm256_fnmadd_pd(set1(0.5) * theta * theta, inv_um, _mm256_fnmadd_pd(set1(k.sigma_t_rho), tt, log_g));
    const __m256d val = c * exp_pd(arg) * inv_norm;
    _mm256_storeu_pd(f + i, _mm256_and_pd(lit, val));
    const int sp = _mm256_movemask_pd(_mm256_andnot_pd(_mm256_and_pd(in_tail, in_range), lit));
    for (int j = 0; j < 4; ++j) special[i + j] = (sp >> j) & 1;
  }
}

void single_nodes_avx2(const SingleKernelData& k, const double o[3], const double d[3], double delta, double h,
                       const double* theta, const double* w, int n, double* g) {
  const __m256d ox = set1(o[0]), oy = set1(o[1]), oz = set1(o[2]);
  const __m256d dx = set1(d[0]), dy = set1(d[1]), dz = set1(d[2]);
  const __m256d zero = _mm256_setzero_pd(), one = set1(1.0), hh = set1(h);
  const __m256d cc = set1(k.cos_cone * k.cos_cone);
  for (int i = 0; i < n; i += 4) {
    const __m256d tn = tan_pd(_mm256_loadu_pd(theta + i));
    const __m256d t = _mm256_fmadd_pd(hh, tn, set1(delta));
    const __m256d wt = _mm256_loadu_pd(w + i) * hh * _mm256_fmadd_pd(tn, tn, one);  // w dt/dtheta = w h / cos^2
    const __m256d qx = _mm256_fmadd_pd(dx, t, ox), qy = _mm256_fmadd_pd(dy, t, oy), qz = _mm256_fmadd_pd(dz, t, oz);
    const __m256d rho2 = _mm256_fmadd_pd(qy, qy, qx * qx);
    const __m256d dist2 = _mm256_fmadd_pd(qz, qz, rho2);
    // Inside the cone: q.z > 0 and q.z^2 > cos^2 |q|^2 (which also gives |q| > 0).
    const __m256d in = _mm256_and_pd(_mm256_cmp_pd(qz, zero, _CMP_GT_OQ), _mm256_cmp_pd(qz * qz, cc * dist2, _CMP_GT_OQ));
    if (_mm256_movemask_pd(in) == 0) {
      _mm256_storeu_pd(g + i, zero);
      continue;
    }
    const __m256d dist = _mm256_sqrt_pd(dist2), inv_dist = _mm256_div_pd(one, dist);
    const __m256d wx = qx * inv_dist, wy = qy * inv_dist, wz = qz * inv_dist;
    const __m256d psi = angle_atan2_pd(_mm256_sqrt_pd(rho2), qz);
    const __m256d cx = _mm256_fmsub_pd(wy, dz, wz * dy), cy = _mm256_fmsub_pd(wz, dx, wx * dz),
                  cz = _mm256_fmsub_pd(wx, dy, wy * dx);
    const __m256d clen = _mm256_sqrt_pd(_mm256_fmadd_pd(cz, cz, _mm256_fmadd_pd(cy, cy, cx * cx)));
    const __m256d wd = _mm256_fmadd_pd(wz, dz, _mm256_fmadd_pd(wy, dy, wx * dx));
    const __m256d theta_p = angle_atan2_pd(clen, zero - wd);  // angle(wi, -d)
    const __m256d tail = _mm256_fnmadd_pd(set1(k.lobe_k) * psi, psi, set1(-k.sigma_t_rho) * (t + dist));
    const __m256d f = set1(k.c) * inv_dist * inv_dist *
                      exp_pd(_mm256_fnmadd_pd(set1(k.phase_k) * theta_p, theta_p, tail));
    _mm256_storeu_pd(g + i, _mm256_and_pd(in, wt * f));
  }
}

void tan_avx2(const double* x, double* y, int n) {
  for (int i = 0; i < n; i += 4) _mm256_storeu_pd(y + i, tan_pd(_mm256_loadu_pd(x + i)));
}

void asinh_avx2(const double* x, double* y, int n) {
  for (int i = 0; i < n; i += 4) _mm256_storeu_pd(y + i, asinh_pd(_mm256_loadu_pd(x + i)));
}

void exp_avx2(const double* x, double* y, int n) {
  for (int i = 0; i < n; i += 4) _mm256_storeu_pd(y + i, exp_pd(_mm256_loadu_pd(x + i)));
}

void angle_atan2_avx2(const double* y, const double* x, double* out, int n) {
  for (int i = 0; i < n; i += 4)
    _mm256_storeu_pd(out + i, angle_atan2_pd(_mm256_loadu_pd(y + i), _mm256_loadu_pd(x + i)));
}

}  // namespace bs::nb
