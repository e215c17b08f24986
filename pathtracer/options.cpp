#include "pathtracer/options.h"

#include <fmt/format.h>

#include "core/error.h"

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
  if (s.empty()) return "none";
  if (narrow_B_l > 0 && (beam_profile || beam_line)) s += fmt::format(" (bp, line for B_l < {:g})", narrow_B_l);
  return s;
}

void set_strategies(PathTracerOptions& o, const std::string& spec) {
  o.distance_nee = o.equiangular = o.beam_profile = o.beam_line = o.light_tracing = o.joins = false;
  o.narrow_B_l = 0;
  if (spec == "full" || spec == "auto") {
    o.distance_nee = o.equiangular = o.beam_profile = o.beam_line = o.light_tracing = o.joins = true;
    if (spec == "auto") o.narrow_B_l = 1e-3;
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
    else
      throw InputError(fmt::format("--strategies '{}': unknown strategy '{}' (use dist, eq, bp, line, lt, join joined by '+', "
                                   "or auto / full / baseline)", spec, part));
    if (b == std::string::npos) break;
    a = b + 1;
  }
}

}  // namespace bs::pt
