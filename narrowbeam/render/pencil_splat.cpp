#include "render/pencil_splat.h"

#include <algorithm>

#include "core/util/quadrature.h"

namespace bs::nb {

void splat_pencil_beam(const Scene& scene, const Geometry& geometry, int beam, double length, std::vector<double>& img) {
  const BeamLight& b = scene.beams[beam];
  const Camera& cam = scene.require_camera();
  const Medium& m = scene.medium;
  if (!b.is_delta() || !(m.sigma_s > 0) || !(length > 0)) return;
  const int W = cam.width(), H = cam.height();
  const Vec3 e = cam.position(), f = cam.forward();
  // Image-plane axes scaled to one pixel, recovered from the camera's rays.
  const Vec3 dx = cam.generate_ray(0.5 * W + 1, 0.5 * H).d, dy = cam.generate_ray(0.5 * W, 0.5 * H + 1).d;
  const Vec3 ex = dx / dot(dx, f) - f, ey = dy / dot(dy, f) - f;  // one pixel right / down at unit depth
  const Vec3 right = ex / dot(ex, ex), down = ey / dot(ey, ey);   // so that dot(v, right) counts pixels
  const double A = cam.pixel_area();
  const Vec3 p = b.position(), w = b.direction();
  const double c = dot(p - e, f), dd = dot(w, f);
  double z0 = 0, z1 = length;
  const double eps = 1e-9 * (1.0 + std::abs(c));
  if (dd > 0) z0 = std::max(z0, (eps - c) / dd);
  else if (dd < 0) z1 = std::min(z1, (eps - c) / dd);
  else if (c <= eps) return;
  if (!(z1 > z0)) return;
  const double ax = dot(p - e, right), bx = dot(w, right), ay = dot(p - e, down), by = dot(w, down);
  const auto px = [&](double z) { return (ax + bx * z) / (c + dd * z) + 0.5 * W; };
  const auto py = [&](double z) { return (ay + by * z) / (c + dd * z) + 0.5 * H; };
  std::vector<double> cuts{z0, z1};
  // z where the raster coordinate equals k: (a + b z) / (c + d z) = k - half.
  const auto crossings = [&](double a, double bb, double half, double v0, double v1, int n) {
    const int lo = std::max(0, static_cast<int>(std::ceil(std::min(v0, v1)))),
              hi = std::min(n, static_cast<int>(std::floor(std::max(v0, v1))));
    for (int k = lo; k <= hi; ++k) {
      const double kk = k - half, den = bb - kk * dd;
      if (den != 0) {
        const double z = (kk * c - a) / den;
        if (z > z0 && z < z1) cuts.push_back(z);
      }
    }
  };
  crossings(ax, bx, 0.5 * W, px(z0), px(z1), W);
  crossings(ay, by, 0.5 * H, py(z0), py(z1), H);
  std::sort(cuts.begin(), cuts.end());
  const Ray axis{p, w};
  const auto g = [&](double z) {
    const Vec3 y = axis.at(z);
    const double rho = m.rho(y);
    if (!(rho > 0)) return 0.0;
    const Vec3 v = y - e;
    const double dist2 = dot(v, v), dist = std::sqrt(dist2);
    const Vec3 to_y = v / dist;
    if (!geometry.empty() && geometry.occluded(Ray{e, to_y}, 0.0, dist * (1.0 - 1e-9))) return 0.0;
    const double cos_t = dot(to_y, f);
    const double tau = m.sigma_t * (m.column(axis, 0.0, z) + m.column(Ray{e, to_y}, 0.0, dist));
    return m.sigma_s * rho * b.power() * std::exp(-tau) * scene.phase->eval(w, -to_y) /
           (dist2 * A * cos_t * cos_t * cos_t);
  };
  for (size_t i = 0; i + 1 < cuts.size(); ++i) {
    const double za = cuts[i], zb = cuts[i + 1];
    if (!(zb > za)) continue;
    const double zm = 0.5 * (za + zb);
    const int ix = static_cast<int>(std::floor(px(zm))), iy = static_cast<int>(std::floor(py(zm)));
    if (ix < 0 || ix >= W || iy < 0 || iy >= H) continue;
    img[static_cast<size_t>(iy) * W + ix] += integrate(g, za, zb, 1e-8, 0.0, 400).value;
  }
}

}  // namespace bs::nb
