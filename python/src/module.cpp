// beamshaft._core: the C++ library under the Python package (python/beamshaft).
// Thin: scenes through core/scene/scene.h's parser, runs through the same
// bs::Method objects the tools and compare build (pathtracer/main.cpp,
// photon_count/main.cpp, narrowbeam/*_cli.cpp, compare/methods.cpp), EXRs
// through core/util/image.h, metrics through compare/score.h. Images cross as
// (width, height, [names], [float32 arrays of shape (height, width)], {meta}).
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/function.h>
#include <nanobind/stl/map.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/pair.h>
#include <nanobind/stl/shared_ptr.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>
#include <nanobind/stl/vector.h>

#include <beamshaft/version.h>
#include <fmt/format.h>

#include <cstring>
#include <memory>

#include "compare/methods.h"
#include "compare/score.h"
#include "core/cli.h"
#include "core/util/error.h"
#include "core/util/image.h"
#include "core/util/output_check.h"
#include "core/util/parallel.h"
#include "pathtracer/pathtracer_method.h"
#include "photon_count/photon_count_method.h"
#include "run_capture.h"

namespace nb = nanobind;
using nlohmann::json;

namespace {

using Array = nb::ndarray<nb::numpy, float, nb::ndim<2>>;
using InArray = nb::ndarray<const float, nb::ndim<2>, nb::c_contig, nb::device::cpu>;
using PyImage = std::tuple<int, int, std::vector<std::string>, std::vector<Array>, std::map<std::string, std::string>>;

// Moves one plane into a numpy array that owns it.
Array to_array(std::vector<float>&& plane, int width, int height) {
  auto* owned = new std::vector<float>(std::move(plane));
  nb::capsule del(owned, [](void* p) noexcept { delete static_cast<std::vector<float>*>(p); });
  return Array(owned->data(), {static_cast<size_t>(height), static_cast<size_t>(width)}, del);
}

PyImage to_python(bs::Image&& img) {
  std::vector<Array> planes;
  for (auto& p : img.data) planes.push_back(to_array(std::move(p), img.width, img.height));
  return {img.width, img.height, img.channels, std::move(planes), img.meta};
}

bs::Image from_python(int width, int height, const std::vector<std::string>& names, const std::vector<InArray>& planes,
                      const std::map<std::string, std::string>& meta) {
  if (names.size() != planes.size()) throw bs::InputError("image: as many channel names as arrays are needed");
  if (width <= 0 || height <= 0) throw bs::InputError("image: width and height must be positive");
  bs::Image img(width, height);
  for (size_t c = 0; c < names.size(); ++c) {
    const InArray& a = planes[c];
    if (a.shape(0) != static_cast<size_t>(height) || a.shape(1) != static_cast<size_t>(width))
      throw bs::InputError(fmt::format("image: channel '{}' is {} x {}, the image {} x {} (rows x columns)", names[c],
                                       a.shape(0), a.shape(1), height, width));
    if (img.channel_index(names[c]) >= 0) throw bs::InputError(fmt::format("image: channel '{}' twice", names[c]));
    auto& plane = img.add_channel(names[c]);
    plane.assign(a.data(), a.data() + a.size());
  }
  img.meta = meta;
  return img;
}

// The estimator for (kind, name) with the options its tool takes on its
// command line (options: a JSON object; unknown keys are refused).
std::shared_ptr<const bs::Method> make_method(const std::string& kind, const std::string& name, const json& options) {
  const auto refuse_unknown = [&](std::initializer_list<const char*> known) {
    for (const auto& [k, v] : options.items()) {
      bool ok = false;
      for (const char* n : known) ok = ok || k == n;
      if (!ok) throw bs::InputError(fmt::format("options: '{}' is not an option of {} {}", k, kind, name));
    }
  };
  if (kind == "image" && name == "pathtracer") {
    // As pathtracer/main.cpp: --strategies (default auto) first, then the knobs.
    refuse_unknown({"strategies", "max_depth", "rr_depth", "line_splats", "light_paths", "guide_light",
                    "guide_camera", "guide_fraction", "guide_paths"});
    bs::pt::PathTracerOptions opt;
    bs::pt::set_strategies(opt, options.value("strategies", std::string("auto")));
    opt.max_depth = options.value("max_depth", opt.max_depth);
    opt.rr_depth = options.value("rr_depth", opt.rr_depth);
    opt.line_splats = options.value("line_splats", opt.line_splats);
    opt.light_paths = options.value("light_paths", opt.light_paths);
    opt.guide_fraction = options.value("guide_fraction", opt.guide_fraction);
    opt.guide_paths = options.value("guide_paths", opt.guide_paths);
    if (options.contains("guide_light"))
      opt.guide_light = bs::pt::parse_guiding(options.at("guide_light").get<std::string>(), "guide_light");
    if (options.contains("guide_camera"))
      opt.guide_camera = bs::pt::parse_guiding(options.at("guide_camera").get<std::string>(), "guide_camera");
    return bs::pt::make_pathtracer_method(opt);
  }
  if (kind == "psi" && name == "photon_count") {
    // As photon_count/main.cpp: --tally, default all (compare's registry scores psi alone).
    refuse_unknown({"tally"});
    return bs::pc::make_photon_count_method(bs::pc::Tallies::parse(options.value("tally", std::string("all"))));
  }
  refuse_unknown({});
  const auto k = bs::cmp::output_kind_from(kind);
  if (!k) throw bs::InputError(fmt::format("kind '{}': must be \"image\" or \"psi\"", kind));
  return bs::cmp::default_registry().instance(*k, name);  // throws InputError naming what exists
}

std::string tool_name(const std::string& kind, const std::string& name) {
  if (name == "pathtracer" || name == "photon_count") return name;
  return kind == "psi" ? "narrowbeam psi" : "narrowbeam render";
}

struct RunOut {
  PyImage image;
  uint64_t samples_done;
  double run_seconds, preprocess_seconds;
  bool interrupted, python_interrupt;
};

RunOut run_method(const std::shared_ptr<const bs::Scene>& scene, const std::string& kind, const std::string& name,
                  uint64_t seed, int threads, uint64_t samples, double time_limit, const std::string& options_json,
                  const std::optional<bs::py::LineSink>& sink) {
  const json options = options_json.empty() ? json::object() : json::parse(options_json);
  if (!options.is_object()) throw bs::InputError("options: must be a dict");
  const auto method = make_method(kind, name, options);
  if (kind == "image") scene->require_camera();
  bs::RunSettings rs;
  rs.seed = seed;
  rs.threads = threads;
  rs.quiet = !sink.has_value();
  rs.samples = samples;
  rs.time_limit = time_limit;
  const bs::py::LineSink no_sink;
  bs::py::CaptureResult cr = bs::py::run_captured(
      [&] {
        const bs::ThreadLimit limit(threads);
        return method->run(*scene, rs);
      },
      sink ? *sink : no_sink);
  bs::RunResult& r = cr.result;
  // The tools' common metadata (core/cli.h), added where the method wrote none.
  bs::CommonOptions o;
  o.seed = seed;
  o.threads = threads;
  for (const auto& [k, v] : bs::common_metadata(*scene, o, tool_name(kind, name))) r.out.meta.insert({k, v});
  r.out.meta["tool"] = "beamshaft (python): " + tool_name(kind, name);
  r.out.meta.insert({"method", method->name()});
  r.out.meta["method_version"] = method->version();
  r.out.meta["interrupted"] = r.interrupted ? "true" : "false";
  return {to_python(std::move(r.out)), r.samples_done, r.run_seconds, r.preprocess_seconds, r.interrupted,
          cr.python_interrupt};
}

bs::cmp::MetricsSpec metrics_spec(const std::string& spec_json) {
  bs::cmp::MetricsSpec m;
  if (spec_json.empty()) return m;
  const json j = json::parse(spec_json);
  for (const auto& [k, v] : j.items()) {
    if (k == "psi_axis_radius") m.psi_axis_radius = v.get<double>();
    else if (k == "psi_axis_bins") m.psi_axis_bins = v.get<int>();
    else if (k == "floor_fraction") m.floor_fraction = v.get<double>();
    else if (k == "resolve_width") m.resolve_width = v.get<double>();
    else if (k == "resolve_fraction") m.resolve_fraction = v.get<double>();
    else throw bs::InputError(fmt::format("metrics: '{}' is not a metrics setting (psi_axis_radius, psi_axis_bins, "
                                          "floor_fraction, resolve_width, resolve_fraction)", k));
  }
  return m;
}

}  // namespace

NB_MODULE(_core, m) {
  m.doc() = "beamshaft's C++ library (use the beamshaft package, not this module)";
  m.attr("code_version") = bs::kCodeVersion;
  nb::exception<bs::InputError>(m, "InputError", PyExc_ValueError);

  nb::class_<bs::Scene>(m, "Scene")
      .def_ro("source", &bs::Scene::source)
      .def_ro("base_dir", &bs::Scene::base_dir)
      .def_prop_ro("effective_json", [](const bs::Scene& s) { return s.effective.dump(); })
      .def_prop_ro("derived_json", [](const bs::Scene& s) { return s.derived().dump(); });

  m.def("load_scene", [](const std::string& path, const std::vector<std::string>& overrides) {
    return std::make_shared<const bs::Scene>(bs::load_scene(path, overrides));
  });
  m.def("parse_scene", [](const std::string& text, const std::string& source, const std::string& base_dir,
                          const std::vector<std::string>& overrides) {
    json j = json::parse(text, nullptr, false);
    if (j.is_discarded()) throw bs::InputError(source + ": not valid JSON");
    return std::make_shared<const bs::Scene>(bs::parse_scene(std::move(j), source, base_dir, overrides));
  });

  m.def("methods", [] {
    std::vector<std::tuple<std::string, std::string, std::string>> out;
    const auto& reg = bs::cmp::default_registry();
    for (const auto kind : {bs::cmp::OutputKind::Image, bs::cmp::OutputKind::Psi})
      for (const auto& n : reg.names(kind)) out.emplace_back(bs::cmp::to_string(kind), n, reg.get(kind, n).budget_unit);
    return out;
  });

  nb::class_<RunOut>(m, "RunOut")
      .def_prop_ro("image", [](const RunOut& r) { return r.image; }, nb::rv_policy::move)  // the arrays own their data
      .def_ro("samples_done", &RunOut::samples_done)
      .def_ro("run_seconds", &RunOut::run_seconds)
      .def_ro("preprocess_seconds", &RunOut::preprocess_seconds)
      .def_ro("interrupted", &RunOut::interrupted)
      .def_ro("python_interrupt", &RunOut::python_interrupt);
  m.def("run", &run_method, nb::arg("scene"), nb::arg("kind"), nb::arg("name"), nb::arg("seed"), nb::arg("threads"),
        nb::arg("samples"), nb::arg("time_limit"), nb::arg("options_json"), nb::arg("sink").none());

  m.def("read_exr", [](const std::string& path) { return to_python(bs::read_exr(path)); });
  m.def("write_exr", [](const std::string& path, int width, int height, const std::vector<std::string>& names,
                        const std::vector<InArray>& planes, const std::map<std::string, std::string>& meta) {
    bs::write_exr(path, from_python(width, height, names, planes, meta));
  });
  // compare score's metrics (compare/score.h) of cand against ref; JSON text.
  m.def("score", [](int width, int height, const std::vector<std::string>& ref_names, const std::vector<InArray>& ref_planes,
                    const std::map<std::string, std::string>& ref_meta, const std::vector<std::string>& cand_names,
                    const std::vector<InArray>& cand_planes, const std::map<std::string, std::string>& cand_meta,
                    const std::string& kind, const std::string& channel, const std::string& spec_json) {
    const bs::Image ref = from_python(width, height, ref_names, ref_planes, ref_meta);
    const bs::Image cand = from_python(width, height, cand_names, cand_planes, cand_meta);
    bs::cmp::ScoreOptions o;
    o.kind = kind;
    o.channel = channel;
    o.metrics = metrics_spec(spec_json);
    bs::cmp::Score s = bs::cmp::score_outputs(ref, cand, o);
    std::string j = bs::cmp::score_json(s, o).dump();
    return std::make_pair(std::move(j), to_python(std::move(s.maps)));  // maps: error, rel_error, z, scored
  });
}
