#include "core/scene/scene.h"

#include <fmt/format.h>

#include <filesystem>

#include "core/util/fileio.h"
#include "core/util/image.h"
#include "core/util/json_path.h"
#include "core/scene/obj_reader.h"
#include "core/scene/json_fields.h"

namespace bs {

// The scene's size limits sit under the EXR reader's, so every image and grid
// a scene asks for can be read back.
static_assert(kMaxExrSide >= kMaxImageSide && kMaxExrSide >= kMaxGridSide,
              "read_exr must accept every image and grid a scene can ask for");

using nlohmann::json;
namespace fs = std::filesystem;

namespace {

// Width in degrees -> the paper's B (rad^2), for p ~ exp(-theta^2 / (4B)):
//   rms:  sqrt(<theta^2>) = 2 sqrt(B)  (also the 1/e half width)
//   hwhm: exp(-w^2/(4B)) = 1/2         -> B = w^2 / (4 ln 2)
//   fwhm: twice the hwhm               -> B = (w/2)^2 / (4 ln 2)
//   sigma: per-axis standard deviation of the planar Gaussian, sqrt(2B)
double width_to_B(const Fields& f) {
  const double w = f.number("width_deg") * kPi / 180.0;
  require_range(f, "width_deg", f.number("width_deg"), 0, 180, true, false);
  const std::string def = f.choice("width_definition", {"rms", "hwhm", "fwhm", "sigma"}, "");
  double B = w * w / 2.0;
  if (def == "rms") B = w * w / 4.0;
  if (def == "hwhm") B = w * w / (4.0 * std::log(2.0));
  if (def == "fwhm") B = 0.25 * w * w / (4.0 * std::log(2.0));
  // Name the field the user wrote, not the B derived from it.
  if (!(B >= 1e-12 && B <= 1e3))
    f.fail("width_deg", fmt::format("gives B = {} rad^2, outside the allowed [1e-12, 1000]", B));
  return B;
}

DensityProfile parse_density(const Fields& f) {
  DensityProfile d;
  const std::string type = f.choice("type", {"constant", "table", "exponential"}, "constant");
  const Vec3 axis = f.vec3("axis", {0, 0, 1});
  if (!(length(axis) > 0)) f.fail("axis", "must be a non-zero vector");
  d.axis = normalize(axis);
  if (type == "constant") {
    d.kind = DensityProfile::Kind::Constant;
    d.rho0 = f.number("rho", 1.0);
    require_range(f, "rho", d.rho0, 0, 1e12);
  } else if (type == "table") {
    d.kind = DensityProfile::Kind::Table;
    d.knot_h = f.numbers("h");
    d.knot_rho = f.numbers("rho");
    if (d.knot_h.size() < 2 || d.knot_h.size() > 100000) f.fail("h", "needs 2 to 100000 knots");
    if (d.knot_rho.size() != d.knot_h.size()) f.fail("rho", "needs as many entries as h");
    for (size_t i = 1; i < d.knot_h.size(); ++i)
      if (!(d.knot_h[i] > d.knot_h[i - 1])) f.fail("h", "must be strictly increasing");
    for (double r : d.knot_rho)
      if (!(r >= 0 && r <= 1e12)) f.fail("rho", "entries must be in [0, 1e12]");
  } else {
    d.kind = DensityProfile::Kind::Exponential;
    d.rho0 = f.number("rho0");
    require_range(f, "rho0", d.rho0, 0, 1e12);
    d.h_ref = f.number("h_ref", 0.0);
    d.scale_height = f.number("scale_height");
    require_range(f, "scale_height", d.scale_height, 0, 1e12, true);
  }
  f.finish();
  return d;
}

Medium parse_medium(const Fields& f) {
  Medium m;
  const bool form_ta = f.has("sigma_t") || f.has("albedo");
  const bool form_sa = f.has("sigma_s") || f.has("sigma_a");
  if (form_ta && form_sa)
    f.fail("sigma_t", "give either sigma_t and albedo, or sigma_s and sigma_a, not a mix");
  if (form_sa) {
    m.sigma_s = f.number("sigma_s");
    m.sigma_a = f.number("sigma_a");
    require_range(f, "sigma_s", m.sigma_s, 0, 1e9);
    require_range(f, "sigma_a", m.sigma_a, 0, 1e9);
    m.sigma_t = m.sigma_s + m.sigma_a;
    if (!(m.sigma_t > 0)) f.fail("sigma_s", "sigma_s + sigma_a must be > 0");
  } else {
    m.sigma_t = f.number("sigma_t");
    require_range(f, "sigma_t", m.sigma_t, 0, 1e9, true);
    const double a = f.number("albedo");
    require_range(f, "albedo", a, 0, 1);
    m.sigma_s = m.sigma_t * a;
    m.sigma_a = m.sigma_t * (1 - a);
  }
  m.density = parse_density(f.object_or_empty("density", Record::as_written));  // absent: constant 1
  if (f.has("slab")) {
    Fields s = f.object("slab");
    m.density.h_min = s.number("z0");
    m.density.h_max = s.number("z1");
    if (!(m.density.h_max > m.density.h_min)) s.fail("z1", "must be greater than z0");
    s.finish();
  }
  f.finish();
  return m;
}

std::shared_ptr<const PhaseFunction> parse_phase(const Fields& f) {
  const std::string type = f.choice("type", {"gaussian", "henyey_greenstein", "isotropic"}, "");
  std::shared_ptr<const PhaseFunction> p;
  if (type == "gaussian") {
    double B;
    if (f.has("B")) {
      if (f.has("width_deg")) f.fail("width_deg", "give either B or width_deg, not both");
      B = f.number("B");
      require_range(f, "B", B, 1e-12, 1e3, false, false);
    } else {
      B = width_to_B(f);
    }
    p = make_gaussian_phase(B);
  } else if (type == "henyey_greenstein") {
    const double g = f.number("g");
    require_range(f, "g", g, -1, 1, true, true);
    p = make_henyey_greenstein_phase(g);
  } else {
    p = make_isotropic_phase();
  }
  f.finish();
  return p;
}

BeamLight parse_beam(const Fields& f) {
  const Vec3 pos = f.vec3("position");
  const Vec3 dir = f.vec3("direction");
  if (!(length(dir) > 0) || !std::isfinite(length(dir))) f.fail("direction", "must be a non-zero finite vector");
  double B_l;
  if (f.has("B_l")) {
    if (f.has("width_deg")) f.fail("width_deg", "give either B_l or width_deg, not both");
    B_l = f.number("B_l");
    if (!(B_l == 0 || (B_l >= 1e-12 && B_l <= 1e3)))
      f.fail("B_l", fmt::format("must be 0 (pencil beam) or in [1e-12, 1000], got {}", B_l));
  } else if (f.has("width_deg")) {
    B_l = width_to_B(f);
  } else {
    f.fail("B_l", "required field is missing (or give width_deg and width_definition)");
  }
  const double power = f.number("power", 1.0);
  require_range(f, "power", power, 0, 1e12);
  f.finish();
  return BeamLight(pos, dir, B_l, power);
}

Camera parse_camera(const Fields& f) {
  const Vec3 pos = f.vec3("position");
  const Vec3 at = f.vec3("look_at");
  const Vec3 up = f.vec3("up", {0, 1, 0});
  const double fov = f.number("fov_deg");
  require_range(f, "fov_deg", fov, 0, 180, true, true);
  const long long w = f.integer("width", 1, kMaxImageSide);
  const long long h = f.integer("height", 1, kMaxImageSide);
  if (w * h > kMaxImagePixels) f.fail("width", fmt::format("width x height must be at most {} pixels", kMaxImagePixels));
  if (!(length(at - pos) > 0)) f.fail("look_at", "must differ from position");
  if (!(length(cross(at - pos, up)) > 1e-12 * length(up) * length(at - pos)))
    f.fail("up", "must not be zero or parallel to the view direction");
  f.finish();
  return Camera(pos, at, up, fov, static_cast<int>(w), static_cast<int>(h));
}

ShapeSpec parse_shape(const Fields& f, const std::string& base_dir) {
  ShapeSpec s;
  const std::string type = f.choice("type", {"plane", "box", "obj"}, "");
  s.albedo = f.number("albedo", 0.5);
  require_range(f, "albedo", s.albedo, 0, 1);
  if (type == "plane") {
    s.kind = ShapeSpec::Kind::Plane;
    s.point = f.vec3("point");
    s.normal = f.vec3("normal");
    if (!(length(s.normal) > 0)) f.fail("normal", "must be a non-zero vector");
    s.half_size = f.number("half_size", 1e4);
    require_range(f, "half_size", s.half_size, 0, 1e7, true);
  } else if (type == "box") {
    s.kind = ShapeSpec::Kind::Box;
    s.min = f.vec3("min");
    s.max = f.vec3("max");
    if (!(s.max.x > s.min.x && s.max.y > s.min.y && s.max.z > s.min.z)) f.fail("max", "must exceed min on every axis");
  } else {
    s.kind = ShapeSpec::Kind::Mesh;
    const fs::path p(f.string("file"));
    s.file = p.is_absolute() ? p.string() : (fs::path(base_dir) / p).string();
    std::error_code ec;
    if (!fs::exists(s.file, ec)) f.fail("file", fmt::format("OBJ file '{}' does not exist", s.file));
    if (!fs::is_regular_file(s.file, ec)) f.fail("file", fmt::format("OBJ file '{}' is not a regular file", s.file));
    // Recorded absolute, so that the record re-loads from any folder.
    const fs::path abs = fs::absolute(s.file, ec);
    f.record_as("file", (ec ? fs::path(s.file) : abs.lexically_normal()).string());
    s.translate = f.vec3("translate", {0, 0, 0});
    s.scale = f.number("scale", 1.0);
    require_range(f, "scale", s.scale, 0, 1e9, true);
    // Read it now, so that a corrupt mesh is refused before any work by every
    // tool, also those that never trace it.
    try {
      (void)read_obj(s.file, s.scale, s.translate);
    } catch (const InputError& e) {
      f.fail("file", e.what());
    }
  }
  f.finish();
  return s;
}

// present: a psi block was given, and then its sizes are required; without
// one, PsiGrid's defaults are the grid.
PsiGrid parse_psi(const Fields& f, size_t n_beams, bool present) {
  PsiGrid g;
  const auto number = [&](const char* key, double d) { return present ? f.number(key) : f.number(key, d); };
  const auto count = [&](const char* key, int d) {
    return static_cast<int>(present ? f.integer(key, 1, kMaxGridSide) : f.integer(key, 1, kMaxGridSide, d));
  };
  g.beam = static_cast<int>(f.integer("beam", 0, 1 << 20, g.beam));
  if (static_cast<size_t>(g.beam) >= n_beams) f.fail("beam", fmt::format("no beam with index {}", g.beam));
  g.z_max = number("z_max", g.z_max);
  require_range(f, "z_max", g.z_max, 0, 1e9, true);
  g.nz = count("nz", g.nz);
  g.r_max = number("r_max", g.r_max);
  require_range(f, "r_max", g.r_max, 0, 1e9, true);
  g.nr = count("nr", g.nr);
  if (static_cast<long long>(g.nz) * g.nr > kMaxGridBins) f.fail("nr", fmt::format("nz x nr must be at most {}", kMaxGridBins));
  f.finish();
  return g;
}

// A choice among the names of E's table (narrowbeam_options.h), recorded as its name.
template <NamedEnum E>
E enum_choice(const Fields& f, const std::string& key, E fallback) {
  return *from_string<E>(f.choice(key, choice_names<E>(), to_string(fallback)));
}

NarrowBeamOptions parse_narrowbeam(const Fields& f) {
  NarrowBeamOptions o;
  o.m2_variant = enum_choice(f, "m2_variant", o.m2_variant);
  o.axis_samples = static_cast<int>(f.integer("axis_samples", 2, 100000000, o.axis_samples));
  o.axis_length = f.number("axis_length", 0.0);
  require_range(f, "axis_length", o.axis_length, 0, 1e9);
  o.psi_threshold = f.number("psi_threshold", o.psi_threshold);
  require_range(f, "psi_threshold", o.psi_threshold, 0, 1e30);
  o.tube = f.boolean("tube", true);
  o.ms_phase = enum_choice(f, "ms_phase", o.ms_phase);
  o.march = enum_choice(f, "march", o.march);
  o.steps = static_cast<int>(f.integer("steps", 1, 1000000, o.steps));
  // Read (and so recorded) only when one of them is given: see scene.h.
  if (f.has("pixel_block") || f.has("pixel_tolerance")) {
    o.pixel_block = static_cast<int>(f.integer("pixel_block", 1, 64, o.pixel_block));
    o.pixel_tolerance = f.number("pixel_tolerance", o.pixel_tolerance);
    require_range(f, "pixel_tolerance", o.pixel_tolerance, 0, 1, true);
  }
  f.finish();
  return o;
}

// Normalises the medium block to the form that holds `key`, so that an
// override of key keeps its partner fixed.
void normalise_medium_form(json& med, const std::string& key, const std::string& source) {
  const bool ta = med.contains("sigma_t") && med.contains("albedo");
  const bool sa = med.contains("sigma_s") && med.contains("sigma_a");
  auto num = [&](const char* k) {
    if (!med[k].is_number()) throw InputError(fmt::format("{}: medium.{}: expected a number", source, k));
    return med[k].get<double>();
  };
  if ((key == "sigma_s" || key == "sigma_a") && ta) {
    const double st = num("sigma_t"), a = num("albedo");
    med.erase("sigma_t");
    med.erase("albedo");
    med["sigma_s"] = st * a;
    med["sigma_a"] = st * (1 - a);
  } else if ((key == "sigma_t" || key == "albedo") && sa) {
    const double ss = num("sigma_s"), sa_ = num("sigma_a");
    med.erase("sigma_s");
    med.erase("sigma_a");
    med["sigma_t"] = ss + sa_;
    med["albedo"] = ss + sa_ > 0 ? ss / (ss + sa_) : 0.0;
  }
}

}  // namespace

void apply_override(json& j, const std::string& assignment, const std::string& source) {
  const size_t eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw InputError(fmt::format("{}: --set '{}': expected key.path=value", source, assignment));
  const std::string key = assignment.substr(0, eq), text = assignment.substr(eq + 1);
  json value = json::parse(text, nullptr, false);
  if (value.is_discarded()) value = text;  // a bare string, e.g. --set phase.type=isotropic
  const std::vector<std::string> parts = split_path(key);
  // The medium-form rule first: overriding one coefficient keeps its partner.
  if (parts.size() == 2 && parts[0] == "medium" && j.contains("medium") && j["medium"].is_object())
    normalise_medium_form(j["medium"], parts[1], source);
  const JsonPathFault f = json_set(j, parts, std::move(value));
  if (!f) return;
  std::string walked;
  for (size_t i = 0; i <= f.part; ++i) walked += (i ? "." : "") + parts[i];
  switch (f.kind) {
    case JsonPathFault::EmptyPart:
      throw InputError(fmt::format("{}: --set '{}': empty key component", source, assignment));
    case JsonPathFault::NoElement:
      throw InputError(fmt::format("{}: --set {}: no array element '{}'", source, walked, parts[f.part]));
    default:
      throw InputError(fmt::format("{}: --set {}: parent is not an object or array", source, walked));
  }
}

Scene parse_scene(json j, const std::string& source, const std::string& base_dir,
                  const std::vector<std::string>& overrides) {
  for (const auto& o : overrides) apply_override(j, o, source);
  Scene s;
  s.source = source;
  s.base_dir = base_dir;
  // Reading records: every value read, defaults included, is the effective
  // scene (core/scene/json_fields.h). The method blocks record what was read, typed.
  json record;
  const Fields top(j, source, "", &record);
  top.string("name", "");
  top.string("description", "");
  s.medium = parse_medium(top.object("medium"));
  s.phase = parse_phase(top.object("phase"));
  const json& beams = top.array("beams");
  if (beams.empty() || beams.size() > kMaxBeams) top.fail("beams", fmt::format("needs 1 to {} beams", kMaxBeams));
  for (size_t i = 0; i < beams.size(); ++i) s.beams.push_back(parse_beam(top.item("beams", i)));
  if (top.has("camera")) s.camera = parse_camera(top.object("camera"));
  if (top.has("geometry")) {
    const json& g = top.array("geometry");
    if (g.size() > 10000) top.fail("geometry", "at most 10000 shapes");
    for (size_t i = 0; i < g.size(); ++i) s.shapes.push_back(parse_shape(top.item("geometry", i), base_dir));
  }
  s.psi = parse_psi(top.object_or_empty("psi", Record::as_read), s.beams.size(), top.has("psi"));
  s.narrowbeam = parse_narrowbeam(top.object_or_empty("narrowbeam", Record::as_read));
  top.finish();
  s.effective = std::move(record);
  return s;
}

Scene load_scene(const std::string& path, const std::vector<std::string>& overrides) {
  check_regular_input(path);  // a FIFO or /dev/zero would block or never end
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  if (!ec && size > (64u << 20)) throw InputError(fmt::format("{}: scene file is larger than 64 MiB", path));
  const std::string text = read_text_file(path);
  json j = json::parse(text, nullptr, false);
  if (j.is_discarded()) {
    // Re-parse with exceptions for the position of the error.
    try {
      const json again = json::parse(text);
      (void)again;
    } catch (const json::parse_error& e) {
      throw InputError(fmt::format("{}: not valid JSON (byte {}): {}", path, e.byte, e.what()));
    } catch (const json::exception& e) {  // e.g. out_of_range.406, a number overflowing a double
      throw InputError(fmt::format("{}: not valid JSON: {}", path, e.what()));
    }
    throw InputError(fmt::format("{}: not valid JSON", path));
  }
  return parse_scene(std::move(j), path, directory_of(path), overrides);
}

const Camera& Scene::require_camera() const {
  if (!camera) throw InputError(fmt::format("{}: camera: this tool renders an image and needs a camera", source));
  return *camera;
}

json Scene::derived() const {
  json b = json::array();
  for (const auto& l : beams) b.push_back(l.B_l());
  return {{"sigma_t", medium.sigma_t}, {"sigma_s", medium.sigma_s}, {"sigma_a", medium.sigma_a},
          {"albedo", medium.albedo()}, {"phase", phase->name()}, {"B", phase->equivalent_B()},
          {"mean_cosine", phase->mean_cosine()}, {"B_l", b}};
}

json psi_grid_json(const PsiGrid& g, const std::string& values, const std::string& var) {
  return {{"beam", g.beam},
          {"nz", g.nz},
          {"nr", g.nr},
          {"z_max", g.z_max},
          {"r_max", g.r_max},
          {"dz", g.dz()},
          {"dr", g.dr()},
          {"frame", "beam frame: origin at the beam position, z along its axis, r = distance from the axis"},
          {"bins", "row i, column j: z in [i dz, (i+1) dz], r in [j dr, (j+1) dr] (exact annuli)"},
          {"values", values},
          {"var", var},
          {"planes", "moments at the bin edges z_i = i dz, i = 0..nz, over the whole plane"}};
}

}  // namespace bs
