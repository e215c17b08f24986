#pragma once
// Small vector maths shared by every estimator. Double precision throughout:
// the stiff cases (optical depths of 200, B down to 1e-8) need it.
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace bs {

inline constexpr double kPi = std::numbers::pi;
inline constexpr double kInf = std::numeric_limits<double>::infinity();

struct Vec3 {
  double x = 0, y = 0, z = 0;
  constexpr Vec3() = default;
  constexpr Vec3(double x_, double y_, double z_) : x(x_), y(y_), z(z_) {}
  constexpr double operator[](int i) const { return i == 0 ? x : (i == 1 ? y : z); }
  constexpr Vec3 operator+(const Vec3& o) const { return {x + o.x, y + o.y, z + o.z}; }
  constexpr Vec3 operator-(const Vec3& o) const { return {x - o.x, y - o.y, z - o.z}; }
  constexpr Vec3 operator-() const { return {-x, -y, -z}; }
  constexpr Vec3 operator*(double s) const { return {x * s, y * s, z * s}; }
  constexpr Vec3 operator/(double s) const { return {x / s, y / s, z / s}; }
  Vec3& operator+=(const Vec3& o) { x += o.x; y += o.y; z += o.z; return *this; }
  Vec3& operator-=(const Vec3& o) { x -= o.x; y -= o.y; z -= o.z; return *this; }
  Vec3& operator*=(double s) { x *= s; y *= s; z *= s; return *this; }
};
constexpr Vec3 operator*(double s, const Vec3& v) { return v * s; }
constexpr double dot(const Vec3& a, const Vec3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
constexpr Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline double length(const Vec3& v) { return std::sqrt(dot(v, v)); }
inline Vec3 normalize(const Vec3& v) { return v / length(v); }
inline bool isfinite(const Vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

// Right-handed orthonormal frame with w as its third axis (Duff et al. 2017),
// continuous except at w = (0,0,-1) where it stays orthonormal.
struct Frame {
  Vec3 u, v, w;
  Frame() : u(1, 0, 0), v(0, 1, 0), w(0, 0, 1) {}
  explicit Frame(const Vec3& n) : w(n) {
    const double sign = std::copysign(1.0, n.z);
    const double a = -1.0 / (sign + n.z);
    const double b = n.x * n.y * a;
    u = {1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x};
    v = {b, sign + n.y * n.y * a, -n.y};
  }
  Vec3 to_local(const Vec3& d) const { return {dot(d, u), dot(d, v), dot(d, w)}; }
  Vec3 to_world(const Vec3& d) const { return u * d.x + v * d.y + w * d.z; }
};

// Direction from polar angle theta about w and azimuth phi.
inline Vec3 spherical_direction(const Frame& f, double cos_theta, double sin_theta, double phi) {
  return f.to_world({sin_theta * std::cos(phi), sin_theta * std::sin(phi), cos_theta});
}

// Angle between unit vectors, accurate for tiny and for near-pi angles
// (acos loses half the digits near 0, which matters for B = 1e-8).
inline double angle_between(const Vec3& a, const Vec3& b) {
  return 2.0 * std::atan2(length(a - b), length(a + b));
}

// The same angle squared, without atan2: what the Gaussian lobe needs
// (exp(-theta^2 / 4B)) at a fraction of the cost. From the chord x = |a - b|^2
// = 4 sin^2(theta/2): theta^2 = 4 asin^2(sqrt(x)/2) = sum_n 2 x^n / (n^2 C(2n, n))
// for x < 0.01 (theta < 0.1; eight terms leave < 1e-20 relative), acos between
// (conditioning 1/sin(theta) <= 10: relative error <= 1e-14), and the series of
// |a + b|^2 for pi - theta < 0.1.
inline double angle_between_sq(const Vec3& a, const Vec3& b) {
  auto series = [](double x) {  // 4 asin^2(sqrt(x)/2), x < 0.01
    return x * (1 + x * (1.0 / 12 + x * (1.0 / 90 + x * (1.0 / 560 + x * (1.0 / 3150 + x * (1.0 / 16632 +
                x * (1.0 / 84084 + x * (1.0 / 411840))))))));
  };
  const Vec3 dm = a - b;
  const double x = dot(dm, dm);
  if (x < 0.01) return series(x);
  if (x > 3.99) {
    const Vec3 dp = a + b;
    const double th = kPi - std::sqrt(series(dot(dp, dp)));
    return th * th;
  }
  const double th = std::acos(1.0 - 0.5 * x);
  return th * th;
}

struct Ray {
  Vec3 o;  // origin, length units
  Vec3 d;  // unit direction
  Vec3 at(double t) const { return o + d * t; }
};

// (1 - exp(-x)) / x, finite and accurate for x -> 0.
inline double one_minus_exp_over(double x) {
  return std::abs(x) < 1e-8 ? 1.0 - 0.5 * x : -std::expm1(-x) / x;
}

}  // namespace bs
