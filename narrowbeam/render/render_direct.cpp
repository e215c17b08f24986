// "direct": the straightforward use of Eq. 15 (paper section 3.2), which the
// paper shows failing (a bright disc around the source, Fig. 4c). Reproduced,
// not repaired:
//   pixel = power * I_d(z_c, r_c, s) + single scattering (as "single"),
// with (z_c, r_c) the camera position in the beam frame and s the pixel's
// direction of light propagation (-d, toward the camera) in that frame.
// Eq. 15 with the fixes of docs/paper-notes.md (sigma_s in A-hat, E0 = rho sigma_s e^{-sigma_s zeta}):
//   I_d = e^{-sigma_a zeta(z)} int_0^z E0(z') N2(s; 2 Sigma^2) N2(r - (z - B z'/Sigma^2) s; 2 C^2) dz',
//   Sigma^2 = B + B_l + sigma_s B (zeta(z) - zeta(z')), C^2 = B z'^2 (1 - B / Sigma^2),
//   N2(x; v) = exp(-|x|^2 / (2 v)) / (2 pi v)   (2-D Gaussian, variance v per axis),
// i.e. the paper's (1/2pi)^4 pi^2 / (Sigma^2 C^2) prefactor written out.
// Directions: s is the paraxial slope s = (-d)_perp / (-d . w), the variable
// of the small-angle equation (dr/dz = s); I_d per unit d^2 s is taken as
// radiance per steradian unchanged (no cos^3 Jacobian), as a literal
// application does. Light arriving from outside the beam's forward
// hemisphere ((-d) . w <= 0) and cameras behind the source (z_c <= 0) get
// I_d = 0: the small-angle theory describes forward-travelling light only.
// The I_d term ignores surfaces (Eq. 15 knows no geometry); the single
// scattering term honours them.
#include <fmt/format.h>

#include "core/util/error.h"
#include "core/util/quadrature.h"
#include "render/image_loop.h"
#include "render/render_methods.h"
#include "render/render_setup.h"

namespace bs::nb {
namespace {

double n2(double x2, double v) { return std::exp(-x2 / (2.0 * v)) / (2.0 * kPi * v); }

// I_d of Eq. 15 per unit beam power at beam-frame camera position (r, z) and slope s.
double eq15(const Scene& scene, const BeamLight& beam, double z, double rx, double ry, double sx, double sy) {
  const Medium& m = scene.medium;
  if (!(z > 0) || !(m.sigma_s > 0)) return 0.0;
  const double B = scene.phase->equivalent_B(), B_l = beam.B_l();
  const Ray axis{beam.position(), beam.direction()};
  const double zeta_z = m.column(axis, 0.0, z);
  const double s2 = sx * sx + sy * sy;
  const auto f = [&](double zp) {
    const double zeta_p = m.column(axis, 0.0, zp);
    const double rho = m.rho(axis.at(zp));
    if (!(rho > 0)) return 0.0;
    const double E0 = rho * m.sigma_s * std::exp(-m.sigma_s * zeta_p);
    const double Sig2 = B + B_l + m.sigma_s * B * (zeta_z - zeta_p);
    const double C2 = std::max(B * zp * zp * (1.0 - B / Sig2), 1e-300);
    const double k = z - B * zp / Sig2;
    const double dx = rx - k * sx, dy = ry - k * sy;
    return E0 * n2(s2, 2.0 * Sig2) * n2(dx * dx + dy * dy, 2.0 * C2);
  };
  double sum = 0;
  constexpr int kPanels = 16;
  for (int i = 0; i < kPanels; ++i)
    sum += integrate(f, z * i / kPanels, z * (i + 1) / kPanels, 1e-6, 0.0, 200).value;
  return std::exp(-m.sigma_a * zeta_z) * sum;
}

class DirectMethod : public RenderMethod {
 public:
  DirectMethod() : RenderMethod("direct", "1") {}
  RunResult run(const Scene& scene, const RunSettings& settings) const override {
    const Camera& cam = scene.require_camera();
    // Legitimately undefined: a pencil beam whose axis runs through the eye
    // puts the eye on the line where Eq. 15's C^2 -> 0 for every z', so I_d
    // diverges in every pixel. Refuse instead of writing Inf.
    for (const BeamLight& b : scene.beams) {
      const Vec3 d = cam.position() - b.position();
      const double along = dot(d, b.direction());
      if (b.is_delta() && along > 0 && length(d - b.direction() * along) <= 1e-9 * (1.0 + length(d)))
        throw InputError(
            "direct: a pencil beam (B_l = 0) aimed at the camera makes Eq. 15 diverge on its axis; "
            "give the beam B_l > 0 or move the camera off the axis");
    }
    const RenderOptions opt = render_options(scene, settings);
    const SingleBeams sb(scene, opt);
    const PixelRefine refine = pixel_refine(scene, opt.pixel_block, opt.pixel_tolerance);
    LoopResult lr = render_pixels(cam, settings, "direct", false, [&](int x, int y) {
      const ViewRay v = view_ray(cam, sb.geometry, x, y);
      PixelOut p;
      p.t_end = v.t_end;
      p.single = sb.pixel_single(v, x, y, kSingleRelTol);
      for (const BeamLight& beam : scene.beams) {
        const Frame& fr = beam.frame();
        const Vec3 e = fr.to_local(cam.position() - beam.position());
        const Vec3 w = fr.to_local(-v.ray.d);  // propagation direction of the light seen
        if (w.z > 0) p.multiple += beam.power() * eq15(scene, beam, e.z, e.x, e.y, w.x / w.z, w.y / w.z);
      }
      return p;
    }, &refine);
    const double run_s = lr.seconds + sb.splat_s;
    RunResult r = loop_result(std::move(lr), scene, 0, sb.preprocess_s, run_s, &refine);
    r.out.meta["direct_form"] = "Eq. 15 (paper form, docs/paper-notes.md fixes), slope s, 0 outside the forward hemisphere";
    return r;
  }
};

}  // namespace

std::unique_ptr<Method> make_direct_method() { return std::make_unique<DirectMethod>(); }

}  // namespace bs::nb
