#include "render/render_setup.h"

#include <fmt/format.h>

#include "core/util/error.h"
#include "core/util/progress.h"
#include "render/pencil_splat.h"

namespace bs::nb {

RenderOptions render_options(const Scene& scene, const RunSettings& settings) {
  const NarrowBeamOptions& n = scene.narrowbeam;
  RenderOptions o;
  o.m2 = n.m2_variant;
  o.axis_samples = n.axis_samples;
  if (o.axis_samples < 2) throw InputError(fmt::format("narrowbeam.axis_samples: {} must be >= 2", o.axis_samples));
  o.axis_length = n.axis_length;
  if (!(o.axis_length >= 0)) throw InputError("narrowbeam.axis_length: must be >= 0 (0 = automatic)");
  o.psi_th = n.psi_threshold;
  o.tube = n.tube;
  if (!(o.psi_th > 0) && o.tube)
    throw InputError("narrowbeam.psi_threshold: must be > 0 for the boundary tube (or set narrowbeam.tube=false)");
  o.ms = n.ms_phase;
  o.march = n.march;
  o.steps = n.steps;
  if (settings.samples > 0) {
    if (settings.samples > 1000000) throw InputError(fmt::format("samples: {} steps per ray is more than 1000000", settings.samples));
    o.steps = static_cast<int>(settings.samples);
  }
  if (o.steps < 1) throw InputError("narrowbeam.steps: must be >= 1");
  o.pixel_block = n.pixel_block;
  o.pixel_tolerance = n.pixel_tolerance;
  // The scene reader's ranges, for scenes built in code.
  if (o.pixel_block < 1 || o.pixel_block > 64)
    throw InputError(fmt::format("narrowbeam.pixel_block: {} must be in [1, 64]", o.pixel_block));
  if (!(o.pixel_tolerance > 0 && o.pixel_tolerance <= 1))
    throw InputError(fmt::format("narrowbeam.pixel_tolerance: {} must be in (0, 1]", o.pixel_tolerance));
  return o;
}

BeamExtent beam_extent(const Scene& scene, const Geometry& geometry, int beam, const RenderOptions& o) {
  const BeamLight& b = scene.beams[beam];
  const Medium& m = scene.medium;
  BeamExtent e;
  if (o.axis_length > 0) {
    e.reach = o.axis_length;
  } else {
    const double cam_dist = scene.camera ? length(scene.camera->position() - b.position()) : 0.0;
    double reach = 100.0 * (cam_dist + (m.sigma_t > 0 ? 1.0 / m.sigma_t : 1.0));
    const Vec3 w = b.direction();
    const Vec3 p = b.position();
    if (m.sigma_a > 0) {
      const double z = m.density.invert_column(dot(p, m.density.axis), dot(w, m.density.axis), 25.0 / m.sigma_a);
      reach = std::min(reach, z);
    }
    if (m.homogeneous() && m.sigma_t > 0 && m.density.rho0 > 0 && scene.camera)
      reach = std::min(reach, cam_dist + 25.0 / (m.sigma_t * m.density.rho0));
    e.reach = std::max(reach, 1e-9);
  }
  e.axis = e.reach;
  if (!geometry.empty()) {
    if (auto hit = geometry.intersect(Ray{b.position(), b.direction()}, 0.0, e.reach)) e.axis = std::min(e.axis, hit->t);
  }
  return e;
}

ViewRay view_ray(const Camera& cam, const Geometry& geo, int x, int y) {
  ViewRay v;
  v.ray = cam.generate_ray(x + 0.5, y + 0.5);
  if (!geo.empty()) {
    if (auto hit = geo.intersect(v.ray, 0.0, kInf)) v.t_end = hit->t;
  }
  return v;
}

SingleBeams::SingleBeams(const Scene& scene_, const RenderOptions& opt) : scene(scene_) {
  const double t_pre = now_seconds();
  geometry = scene.make_geometry();
  ss.reserve(scene.beams.size());
  for (size_t b = 0; b < scene.beams.size(); ++b) {
    ss.emplace_back(scene, geometry, static_cast<int>(b));
    ext.push_back(beam_extent(scene, geometry, static_cast<int>(b), opt));
  }
  preprocess_s = now_seconds() - t_pre;
  const double t_splat = now_seconds();
  const Camera& cam = scene.require_camera();
  pencil.assign(static_cast<size_t>(cam.width()) * cam.height(), 0.0);
  for (size_t b = 0; b < scene.beams.size(); ++b) splat_pencil_beam(scene, geometry, static_cast<int>(b), ext[b].axis, pencil);
  splat_s = now_seconds() - t_splat;
}

double SingleBeams::pixel_single(const ViewRay& v, int x, int y, double rel_tol) const {
  double sum = pencil[static_cast<size_t>(y) * scene.require_camera().width() + x];
  for (size_t b = 0; b < ss.size(); ++b) {
    double t0, t1;
    if (clip_to_ball(v.ray, scene.beams[b].position(), ext[b].reach, v.t_end, &t0, &t1))
      sum += ss[b].integrate(v.ray, t0, t1, rel_tol);
  }
  return sum;
}

}  // namespace bs::nb
