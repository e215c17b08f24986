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
  return s.empty() ? "none" : s;
}

void set_strategies(PathTracerOptions& o, const std::string& spec) {
  o.distance_nee = o.equiangular = o.beam_profile = o.beam_line = false;
  if (spec == "full") {
    o.distance_nee = o.equiangular = o.beam_profile = o.beam_line = true;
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
    else
      throw InputError(fmt::format("--strategies '{}': unknown strategy '{}' (use dist, eq, bp, line joined by '+', "
                                   "or full / baseline)", spec, part));
    if (b == std::string::npos) break;
    a = b + 1;
  }
}

}  // namespace bs::pt
