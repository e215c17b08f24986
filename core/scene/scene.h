#pragma once
// The one scene model every method reads (format: docs/scene-format.md).
// Parsing (JSON -> validated fields) happens in scene.cpp; building the
// Embree geometry is left to the estimators that need it (make_geometry).
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/physics/beam.h"
#include "core/scene/camera.h"
#include "core/scene/geometry.h"
#include "core/physics/medium.h"
#include "core/scene/narrowbeam_options.h"
#include "core/physics/phase.h"

namespace bs {

// Cylindrical grid in a beam's frame: z along the beam from its source, r the
// distance from its axis. Bin (i, j) is the annulus z in [i dz, (i+1) dz],
// r in [j dr, (j+1) dr]; every tally and model value is the average over the
// bin's volume (not a point value at its centre).
struct PsiGrid {
  int beam = 0;         // index into Scene::beams
  double z_max = 10.0;  // length
  int nz = 100;
  double r_max = 2.0;   // length
  int nr = 100;
  double dz() const { return z_max / nz; }
  double dr() const { return r_max / nr; }
};

// The grid and its conventions (frame, bins, planes) as written into every
// Psi output; `values` and `var` say what this producer's bin values and
// variances are.
nlohmann::json psi_grid_json(const PsiGrid& g, const std::string& values, const std::string& var);

// Options of the narrow-beam methods (narrowbeam/), kept in the scene so that
// sweeps can vary them and every output records them. The enums and their
// names: narrowbeam_options.h.
struct NarrowBeamOptions {
  M2Variant m2_variant = M2Variant::Paper;
  int axis_samples = 4096;           // pre-process samples z_0..z_n along each beam
  double axis_length = 0;            // length of the pre-processed axis; 0 = automatic
  double psi_threshold = 1e-4;       // boundary tube Psi_th, relative to the beam power per unit area (1/length^2)
  bool tube = true;                  // march only inside the boundary tube
  MsReading ms_phase = MsReading::Transport;
  MarchScheme march = MarchScheme::Uniform;
  int steps = 256;                   // samples per view ray (uniform) or budget (adaptive)
  // Image-space refinement of the renderers (narrowbeam/render/pixel_refine.h):
  // pixels evaluated first every pixel_block pixels, blocks split where the
  // bilinear interpolant misses by more than pixel_tolerance. 1 = every pixel.
  // Recorded in the effective scene only when given, so scenes without them
  // keep their cache keys.
  int pixel_block = 1;
  double pixel_tolerance = 0.01;     // relative
};

struct Scene {
  std::string source;        // file it came from, for messages
  std::string base_dir;      // folder relative paths resolve against
  nlohmann::json effective;  // the scene after overrides with every default filled in; re-loadable
  Medium medium;
  std::shared_ptr<const PhaseFunction> phase;
  std::vector<BeamLight> beams;
  std::optional<Camera> camera;
  std::vector<ShapeSpec> shapes;
  PsiGrid psi;
  NarrowBeamOptions narrowbeam;

  const Camera& require_camera() const;  // throws InputError naming the file
  bool has_geometry() const { return !shapes.empty(); }
  Geometry make_geometry() const { return Geometry(shapes); }
  // Derived physical values (all four coefficients, B, each B_l) for records.
  nlohmann::json derived() const;
};

// Size limits checked at parse time, before anything is allocated.
inline constexpr long long kMaxImageSide = 16384;
inline constexpr long long kMaxImagePixels = 1LL << 26;
inline constexpr long long kMaxGridSide = 20000;
inline constexpr long long kMaxGridBins = 20000000;
// Beams per scene: the path tracer keeps per-beam samplers in fixed arrays of this size.
inline constexpr size_t kMaxBeams = 64;

// Reads a scene file, applies `overrides` ("a.b.0.c=value", value as JSON or a
// bare string) and validates. Throws InputError with "file: field: problem".
Scene load_scene(const std::string& path, const std::vector<std::string>& overrides = {});
Scene parse_scene(nlohmann::json j, const std::string& source, const std::string& base_dir,
                  const std::vector<std::string>& overrides = {});
// Applies one override to a raw scene JSON (exposed for compare's sweeps).
// Setting one of the medium coefficients keeps its partner fixed: sigma_s
// with sigma_a, albedo with sigma_t (and sigma_t with albedo).
void apply_override(nlohmann::json& j, const std::string& assignment, const std::string& source);

}  // namespace bs
