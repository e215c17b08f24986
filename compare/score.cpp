#include "score.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "core/util/error.h"
#include "core/util/image_png.h"
#include "core/util/preview.h"
#include "methods.h"

namespace bs::cmp {

namespace {

using nlohmann::json;

std::string channel_list(const Image& img) {
  std::string s;
  for (const auto& c : img.channels) s += (s.empty() ? "" : ", ") + c;
  return s.empty() ? "none" : s;
}

// The scene blocks a kind's values depend on: method settings (narrowbeam)
// and the other kind's raster never change the reference.
json physical_scene(const Image& img, OutputKind kind) {
  const auto it = img.meta.find("scene");
  if (it == img.meta.end()) return nullptr;
  json j = json::parse(it->second, nullptr, false);
  if (!j.is_object()) return nullptr;
  j.erase("narrowbeam");
  j.erase(kind == OutputKind::Psi ? "camera" : "psi");
  return j;
}

}  // namespace

Score score_outputs(const Image& ref, const Image& cand, const ScoreOptions& o) {
  Score s;
  if (o.kind.empty()) {
    s.kind = ref.channel_index("psi") >= 0 ? OutputKind::Psi : OutputKind::Image;
  } else if (const auto k = output_kind_from(o.kind)) {
    s.kind = *k;
  } else {
    throw InputError(fmt::format("--kind {}: must be image or psi", o.kind));
  }
  s.ref_channel = value_channel(s.kind);
  s.cand_channel = o.channel.empty() ? s.ref_channel : o.channel;
  if (ref.channel_index(s.ref_channel) < 0)
    throw InputError(fmt::format("the reference has no channel '{}' for kind {} (it has: {})", s.ref_channel, to_string(s.kind),
                                 channel_list(ref)));
  if (cand.channel_index(s.cand_channel) < 0)
    throw InputError(fmt::format("the candidate has no channel '{}' (it has: {}); name its value channel with --channel",
                                 s.cand_channel, channel_list(cand)));
  if (cand.width != ref.width || cand.height != ref.height)
    throw InputError(fmt::format("the candidate is {} x {}, the reference {} x {}{}", cand.width, cand.height, ref.width,
                                 ref.height, s.kind == OutputKind::Psi ? " (nr columns x nz rows)" : " (camera pixels)"));
  const std::string rvar = s.ref_channel + ".var", cvar = s.cand_channel + ".var";
  s.ref_has_var = ref.channel_index(rvar) >= 0;
  s.cand_has_var = cand.channel_index(cvar) >= 0;
  if (!s.ref_has_var)
    s.warnings.push_back(fmt::format("the reference has no '{}': its noise floor counts as 0 and the error's "
                                     "interval leaves the reference's noise out",
                                     rvar));
  const json rs = physical_scene(ref, s.kind), cs = physical_scene(cand, s.kind);
  if (!rs.is_null() && !cs.is_null() && rs != cs)
    s.warnings.push_back("the two files' scene metadata differ outside the method settings: they may not show the same scene");

  s.region = make_region(s.kind, ref.width, ref.height, o.metrics, psi_dr_of(ref));
  const std::vector<float>& x = cand.channel(s.cand_channel);
  const std::vector<float>& r = ref.channel(s.ref_channel);
  const std::vector<float>* xv = s.cand_has_var ? &cand.channel(cvar) : nullptr;
  const std::vector<float>* rv = s.ref_has_var ? &ref.channel(rvar) : nullptr;
  s.m = compute_metrics(x, xv, r, rv, s.region, o.metrics, {variance_dof_of(cand), variance_dof_of(ref)});
  std::optional<FlipResult> flip;
  if (s.kind == OutputKind::Image) {
    flip = image_flip_map(x, r, ref.width, ref.height);
    if (flip) s.m.flip = flip->mean;
  }

  s.maps = Image(ref.width, ref.height);
  s.maps.add_channel("error");
  s.maps.add_channel("rel_error");
  s.maps.add_channel("z");
  s.maps.add_channel("scored");
  auto& err = s.maps.data[0];
  auto& rel = s.maps.data[1];
  auto& z = s.maps.data[2];
  auto& scored = s.maps.data[3];
  for (size_t i = 0; i < r.size(); ++i) {
    const double d = static_cast<double>(x[i]) - r[i];
    const double v = (rv ? std::max(0.0f, (*rv)[i]) : 0.0) + (xv ? std::max(0.0f, (*xv)[i]) : 0.0);
    const double denom = std::max(std::abs(static_cast<double>(r[i])), s.m.eps_floor);
    err[i] = static_cast<float>(d);
    scored[i] = s.region.mask[i] ? 1.0f : 0.0f;
    rel[i] = s.region.mask[i] && denom > 0 ? static_cast<float>(std::abs(d) / denom) : 0.0f;
    z[i] = v > 0 ? static_cast<float>(d / std::sqrt(v)) : 0.0f;
  }
  if (flip) s.maps.add_channel("flip") = std::move(flip->map);  // the HDR-FLIP map, in [0, 1]
  s.maps.meta["kind"] = to_string(s.kind);
  s.maps.meta["region"] = s.region.description;
  s.maps.meta["score"] = score_json(s, o).dump();
  return s;
}

std::vector<unsigned char> encode_score_png(const Image& ref, const Image& cand, const Score& s, const std::string& path) {
  const std::vector<float>& r = ref.channel(s.ref_channel);
  const Scale values = log_scale_of(r);
  const Scale errors = signed_scale_of(s.maps.channel("error"), s.maps.channel("scored"));
  const int w = ref.width, h = ref.height;
  const Rgb8 panels = side_by_side({with_colour_bar(false_colour(r, w, h, values), values),
                                    with_colour_bar(false_colour(cand.channel(s.cand_channel), w, h, values), values),
                                    with_colour_bar(false_colour(s.maps.channel("error"), w, h, errors), errors)});
  return encode_png_rgb8(panels.width, panels.height, panels.px.data(), path);
}

json score_json(const Score& s, const ScoreOptions& o) {
  json j = metrics_json(s.m, s.cand_has_var);
  j.update({{"kind", s.kind},
            {"reference_channel", s.ref_channel},
            {"candidate_channel", s.cand_channel},
            {"region", s.region.description},
            {"non_finite", s.m.non_finite},
            {"wall_time_s", std::isfinite(o.time_s) ? json(o.time_s) : json(nullptr)},
            {"metrics", metrics_spec_json(o.metrics)},
            {"warnings", s.warnings}});
  return j;
}

}  // namespace bs::cmp
