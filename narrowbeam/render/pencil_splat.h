#pragma once
// Single scattering from a pencil beam (B_l = 0) onto the image. A pencil
// beam is a line: a camera ray through a pixel centre never meets it, but the
// pixel's mean radiance over its footprint (core/scene/camera.h) is finite:
//   L_pix = int_{z in pixel} sigma_s rho(y) P e^{-tau_l(z)} p(w, u) T(e, y) V / (|y - e|^2 A cos^3 theta) dz,
// y = x_l + z w, u = (e - y)/|e - y| (propagation toward the camera), A the
// pixel area on the unit-distance image plane, theta the angle of y - e to
// the view axis. The line is cut exactly at the pixel boundaries (the raster
// coordinates of y are ratios of linear functions of z) and each piece is
// integrated by adaptive Gauss-Kronrod. Used by all three renderers for
// pencil beams (for Gaussian beams the point-sampled integral is used).
#include <vector>

#include "core/scene/scene.h"

namespace bs::nb {

// Adds beam `beam`'s pencil-beam single scattering into img (width*height,
// row-major), over the beam's first `length` (cut at the first surface).
void splat_pencil_beam(const Scene& scene, const Geometry& geometry, int beam, double length, std::vector<double>& img);

}  // namespace bs::nb
