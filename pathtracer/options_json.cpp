#include "pathtracer/options_json.h"

#include <limits>

namespace bs::pt {

using nlohmann::json;
using P = PathTracerOptions;

namespace {

// One table per type: the JSON key, the field, and its range (the ranges
// PathTracerMethod's constructor checks, here refused at parse time with
// the field's name).
struct BoolOption {
  const char* key;
  bool P::*field;
};
struct IntOption {
  const char* key;
  int P::*field;
  long long lo, hi;
};
struct RealOption {
  const char* key;
  double P::*field;
  double lo, hi;
  bool lo_open, hi_open;
};
struct GuidingOption {
  const char* key;
  P::Guiding P::*field;
};

constexpr long long kBig = std::numeric_limits<int>::max();
constexpr double kHuge = 1e300;

const BoolOption kBools[] = {{"distance_nee", &P::distance_nee}, {"equiangular", &P::equiangular},
                             {"beam_profile", &P::beam_profile}, {"beam_line", &P::beam_line},
                             {"light_tracing", &P::light_tracing}, {"joins", &P::joins},
                             {"join_pool", &P::join_pool}};
const IntOption kInts[] = {{"max_depth", &P::max_depth, 1, kBig},
                           {"rr_depth", &P::rr_depth, 0, kBig},
                           {"rr_tail_depth", &P::rr_tail_depth, 0, kBig},
                           {"line_splats", &P::line_splats, 1, kBig},
                           {"light_paths", &P::light_paths, 1, kBig},
                           {"guide_paths", &P::guide_paths, 1, kBig},
                           {"guide_camera_passes", &P::guide_camera_passes, 0, 64},
                           {"join_pool_size", &P::join_pool_size, 1, kBig},
                           {"join_subpaths", &P::join_subpaths, 1, 16},
                           {"join_candidates", &P::join_candidates, -1, 16}};
// kHuge stands for "finite" (the constructor's isfinite), a little stricter:
// values above 1e300 are refused here too.
const RealOption kReals[] = {{"narrow_B_l", &P::narrow_B_l, 0, kHuge, false, false},
                             {"rr_tail", &P::rr_tail, 0, 1, true, false},
                             {"guide_fraction", &P::guide_fraction, 0, 1, true, true},
                             {"join_thinning", &P::join_thinning, 0, 1, false, true},
                             {"join_range", &P::join_range, 0, kHuge, false, false}};
const GuidingOption kGuiding[] = {{"guide_light", &P::guide_light}, {"guide_camera", &P::guide_camera}};

}  // namespace

PathTracerOptions options_from_json(const Fields& f) {
  P o;
  if (f.has("strategies")) {
    try {
      set_strategies(o, f.string("strategies"));
    } catch (const InputError& e) {
      f.fail("strategies", e.what());
    }
  }
  for (const auto& b : kBools) o.*b.field = f.boolean(b.key, o.*b.field);
  for (const auto& i : kInts) o.*i.field = static_cast<int>(f.integer(i.key, i.lo, i.hi, o.*i.field));
  for (const auto& r : kReals) {
    o.*r.field = f.number(r.key, o.*r.field);
    require_range(f, r.key, o.*r.field, r.lo, r.hi, r.lo_open, r.hi_open);
  }
  for (const auto& g : kGuiding) {
    const std::string v = f.choice(g.key, {"on", "off", "auto"}, guiding_name(o.*g.field));
    o.*g.field = parse_guiding(v, g.key);
  }
  f.finish();
  return o;
}

json options_to_json(const PathTracerOptions& o) {
  json j = json::object();
  for (const auto& b : kBools) j[b.key] = o.*b.field;
  for (const auto& i : kInts) j[i.key] = o.*i.field;
  for (const auto& r : kReals) j[r.key] = o.*r.field;
  for (const auto& g : kGuiding) j[g.key] = guiding_name(o.*g.field);
  return j;
}

json options_record(const PathTracerOptions& o) {
  const json all = options_to_json(o), defaults = options_to_json(PathTracerOptions{});
  json out = json::object();
  for (auto it = all.begin(); it != all.end(); ++it)
    if (defaults.at(it.key()) != it.value()) out[it.key()] = it.value();
  return out;
}

}  // namespace bs::pt
