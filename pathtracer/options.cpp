#include "pathtracer/options.h"

#include <fmt/format.h>

#include "core/util/error.h"

namespace bs::pt {

std::string PathTracerOptions::strategy_name() const {
  std::string s;
  auto add = [&](bool on, const char* n) {
    if (!on) return;
    if (!s.empty()) s += "+";
    s += n;
  };
  add(distance_nee, "dist");
  add(equiangular, "eq");
  add(beam_profile, "bp");
  add(beam_line, "line");
  add(light_tracing, "lt");
  add(joins, "join");
  add(guide_light == Guiding::On, "lguide");
  add(guide_camera == Guiding::On, "cguide");
  if (s.empty()) return "none";
  if (narrow_B_l > 0 && (beam_profile || beam_line)) s += fmt::format(" (bp, line for B_l < {:g})", narrow_B_l);
  return s;
}

void set_strategies(PathTracerOptions& o, const std::string& spec) {
  o.distance_nee = o.equiangular = o.beam_profile = o.beam_line = o.light_tracing = o.joins = false;
  o.narrow_B_l = 0;
  using G = PathTracerOptions::Guiding;
  o.guide_light = o.guide_camera = G::Off;
  if (spec == "full" || spec == "auto") {
    o.distance_nee = o.equiangular = o.beam_profile = o.beam_line = o.light_tracing = o.joins = true;
    o.guide_light = o.guide_camera = G::On;
    if (spec == "auto") o.narrow_B_l = 1e-3, o.guide_light = G::Auto, o.guide_camera = G::Off;
    return;
  }
  if (spec == "baseline") {
    o.distance_nee = true;
    return;
  }
  size_t a = 0;
  for (;;) {
    const size_t b = spec.find('+', a);
    const std::string part = spec.substr(a, b == std::string::npos ? std::string::npos : b - a);
    if (part == "dist") o.distance_nee = true;
    else if (part == "eq") o.equiangular = true;
    else if (part == "bp") o.beam_profile = true;
    else if (part == "line") o.beam_line = true;
    else if (part == "lt") o.light_tracing = true;
    else if (part == "join") o.joins = true;
    else if (part == "lguide") o.guide_light = G::On;
    else if (part == "cguide") o.guide_camera = G::On;
    else
      throw InputError(fmt::format("--strategies '{}': unknown strategy '{}' (use dist, eq, bp, line, lt, join, lguide, cguide joined by '+', "
                                   "or auto / full / baseline)", spec, part));
    if (b == std::string::npos) break;
    a = b + 1;
  }
}

PathTracerOptions::Guiding parse_guiding(const std::string& s, const std::string& what) {
  if (s == "on") return PathTracerOptions::Guiding::On;
  if (s == "off") return PathTracerOptions::Guiding::Off;
  if (s == "auto") return PathTracerOptions::Guiding::Auto;
  throw InputError(fmt::format("{} '{}': use on, off or auto", what, s));
}

const char* guiding_name(PathTracerOptions::Guiding g) {
  return g == PathTracerOptions::Guiding::On ? "on" : g == PathTracerOptions::Guiding::Off ? "off" : "auto";
}

}  // namespace bs::pt
