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
