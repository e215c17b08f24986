#include "photon_output.h"

#include <fmt/format.h>

#include <cmath>

#include "batch_tally.h"
#include "core/util/error.h"

namespace bs::pc {

using nlohmann::json;

json grid_json(const PsiGrid& g) {
  return psi_grid_json(g,
                       "bin-volume averages of the fluence (track-length estimator), W/m^2 for the beam's power; not "
                       "values at the bin centre",
                       "<channel>.var is the squared standard error of the bin mean, from independent photon batches");
}

json moments_json(const PhotonCountResult& r) {
  const double dz = r.grid.dz();
  json z = json::array();
  for (size_t i = 0; i < r.M0.mean.size(); ++i) z.push_back(static_cast<double>(i) * dz);
  json by_order = json::object();
  const char* names[kOrders] = {"direct", "order1", "order2", "order3", "order4plus"};
  for (int o = 0; o < kOrders; ++o)
    by_order[names[o]] = {{"M0", r.M0_order[o].mean}, {"M0_se", r.M0_order[o].se},
                          {"M2", r.M2_order[o].mean}, {"M2_se", r.M2_order[o].se}};
  return {{"z", z},
          {"definition", "scattered light (orders >= 1): M0 = net flux through the plane z (W), M2 = net flux "
                         "weighted by r^2 (W length^2), r2 = M2/M0 (length^2); by_order splits them like the "
                         "fluence channels (direct = unscattered)"},
          {"M0", r.M0.mean},
          {"M0_se", r.M0.se},
          {"M2", r.M2.mean},
          {"M2_se", r.M2.se},
          {"r2", r.r2.mean},
          {"r2_se", r.r2.se},
          {"within_r_max", {{"definition", "the same, counting only crossings at r < r_max"},
                            {"M0", r.M0_in.mean}, {"M0_se", r.M0_in.se}, {"M2", r.M2_in.mean},
                            {"M2_se", r.M2_in.se}, {"r2", r.r2_in.mean}, {"r2_se", r.r2_in.se}}},
          {"by_order", by_order}};
}

json totals_json(const PhotonCountResult& r) {
  json t = json::object();
  const auto& names = PhotonCountResult::total_names();
  for (size_t q = 0; q < names.size(); ++q) t[names[q]] = {{"mean", r.totals_mean[q]}, {"se", r.totals_se[q]}};
  t["energy_balance_residual"] = r.energy_balance();
  t["definition"] = "per photon, W for the beam's power: launched = absorbed + escaped_z0 + escaped_z1 + "
                    "escaped_elsewhere + roulette_killed - roulette_gained + killed_max_order + walk_capped; "
                    "collisions is the mean number of collisions per photon, walk_capped_photons the fraction "
                    "of photons ended at the walk cap";
  t["photons"] = r.photons;
  t["batches"] = r.batches;
  return t;
}

json walk_cap_json(const PhotonCountResult& r) {
  const double frac = r.photons ? r.total("walk_capped_photons") : 0.0;
  const double launched = r.photons ? r.total("launched") : 0.0, energy = r.photons ? r.total("walk_capped") : 0.0;
  return {{"max_collisions", r.max_collisions},
          {"capped_photons", static_cast<uint64_t>(std::llround(frac * static_cast<double>(r.photons)))},
          {"capped_energy", energy},
          {"capped_energy_fraction", launched > 0 ? energy / launched : 0.0},
          {"definition", "walks ended at their max_collisions-th collision (a bias, not in any fluence "
                         "tally); capped_energy per photon, W for the beam's power"}};
}

std::string walk_cap_warning(const PhotonCountResult& r) {
  const json j = walk_cap_json(r);
  const uint64_t n = j.at("capped_photons").get<uint64_t>();
  if (n == 0) return "";
  return fmt::format("photon_count: warning: {} of {} photons reached the walk cap of {} collisions and were "
                     "ended there ({:.3g} of the launched energy is missing from the tallies; --max-collisions "
                     "raises the cap)",
                     n, r.photons, r.max_collisions, j.at("capped_energy_fraction").get<double>());
}

json mean_cosine_json(const PhotonCountResult& r, const std::vector<double>& cosine_at) {
  return {{"s", cosine_at}, {"mean_cosine", r.mean_cosine.mean}, {"se", r.mean_cosine.se},
          {"definition", "weighted mean of dot(direction, beam axis) over the light alive at path length s"}};
}

std::string moments_csv(const PhotonCountResult& r) {
  std::string out =
      "z,M0,M0_se,M2,M2_se,r2,r2_se,M0_direct,M0_direct_se,M0_order1,M0_order2,M0_order3,M0_order4plus,"
      "M0_in,M0_in_se,r2_in,r2_in_se\n";
  for (size_t i = 0; i < r.M0.mean.size(); ++i) {
    out += fmt::format("{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g}",
                       static_cast<double>(i) * r.grid.dz(), r.M0.mean[i], r.M0.se[i], r.M2.mean[i], r.M2.se[i],
                       r.r2.mean[i], r.r2.se[i], r.M0_order[0].mean[i], r.M0_order[0].se[i]);
    for (int o = 1; o < kOrders; ++o) out += fmt::format(",{:.17g}", r.M0_order[o].mean[i]);
    out += fmt::format(",{:.17g},{:.17g},{:.17g},{:.17g}", r.M0_in.mean[i], r.M0_in.se[i], r.r2_in.mean[i], r.r2_in.se[i]);
    out += "\n";
  }
  return out;
}

Image to_image(const PhotonCountResult& r) {
  Image img(r.grid.nr, r.grid.nz);
  auto put = [&](const std::string& name, const Tally& t) {
    img.add_channel(name);
    img.add_channel(name + ".var");  // (invalidates references into img.data: index afterwards)
    auto& v = img.data[img.data.size() - 2];
    auto& var = img.data.back();
    for (size_t i = 0; i < v.size(); ++i) {
      v[i] = static_cast<float>(t.mean[i]);
      var[i] = static_cast<float>(t.se[i] * t.se[i]);
    }
  };
  const Tallies& t = r.tallies;
  if (t.psi) put("psi", r.psi);
  if (t.orders) {
    put("order1", r.order[1]);
    put("order2", r.order[2]);
    put("order3", r.order[3]);
    put("order4plus", r.order[4]);
  }
  if (t.direct) put("direct", r.order[0]);
  img.meta["tallies"] = t.names();
  img.meta["grid"] = grid_json(r.grid).dump();
  if (t.moments) img.meta["moments"] = moments_json(r).dump();
  img.meta["totals"] = totals_json(r).dump();
  img.meta["walk_cap"] = walk_cap_json(r).dump();
  // Degrees of freedom of the .var channels (from the batch scatter).
  img.meta["variance_dof"] = std::to_string(r.batches > 0 ? r.batches - 1 : 0);
  return img;
}

Tallies output_tallies(const Image& img) {
  const auto it = img.meta.find("tallies");
  if (it == img.meta.end()) return Tallies{};  // written before --tally existed: everything
  try {
    return Tallies::parse(it->second);
  } catch (const InputError&) {
    throw InputError(fmt::format("photon_count output: meta 'tallies' is '{}', not a list of tallies", it->second));
  }
}

namespace {
// The tally that makes channel `base` (without ".var"), or "" if none does.
std::string tally_of_channel(const std::string& base) {
  if (base == "psi") return "psi";
  if (base == "order1" || base == "order2" || base == "order3" || base == "order4plus") return "orders";
  if (base == "direct") return "direct";
  return "";
}
}  // namespace

const std::vector<float>& output_channel(const Image& img, const std::string& name) {
  const std::string var = ".var";
  const bool is_var = name.size() > var.size() && name.compare(name.size() - var.size(), var.size(), var) == 0;
  const std::string tally = tally_of_channel(is_var ? name.substr(0, name.size() - var.size()) : name);
  if (tally.empty())
    throw InputError(fmt::format("photon_count output: '{}' is not one of its channels (psi, order1, order2, "
                                 "order3, order4plus, direct, each with .var)",
                                 name));
  const Tallies t = output_tallies(img);
  const bool on = tally == "psi" ? t.psi : tally == "orders" ? t.orders : t.direct;
  if (!on || img.channel_index(name) < 0)
    throw InputError(fmt::format("photon_count output has no channel '{}': the run tallied only '{}' (rerun "
                                 "photon_count with --tally including {})",
                                 name, t.names(), tally));
  return img.channel(name);
}

json output_moments(const Image& img) {
  const Tallies t = output_tallies(img);
  const auto it = img.meta.find("moments");
  if (!t.moments || it == img.meta.end())
    throw InputError(fmt::format("photon_count output has no plane moments: the run tallied only '{}' (rerun "
                                 "photon_count with --tally including moments)",
                                 t.names()));
  return json::parse(it->second);
}

std::string sibling_path(const std::string& exr_path, const std::string& ext) {
  const std::string suffix = ".exr";
  if (exr_path.size() > suffix.size() && exr_path.compare(exr_path.size() - suffix.size(), suffix.size(), suffix) == 0)
    return exr_path.substr(0, exr_path.size() - suffix.size()) + ext;
  return exr_path + ext;
}

}  // namespace bs::pc
