#include "resume_state.h"

#include <fmt/format.h>

#include <bit>
#include <cmath>
#include <nlohmann/json.hpp>

#include "core/util/error.h"

namespace bs::pc {

namespace {

constexpr uint64_t kMask21 = (1ull << 21) - 1;

std::string channel_name(size_t page, int k) { return fmt::format("pc.state.{}.{}", page, k); }

std::string meta_or_missing(const Image& img, const std::string& k) {
  const auto it = img.meta.find(k);
  return it == img.meta.end() ? std::string("<missing>") : it->second;
}

uint64_t parse_count(const Image& img, const std::string& k) {
  const std::string v = meta_or_missing(img, k);
  try {
    size_t used = 0;
    const unsigned long long n = std::stoull(v, &used);
    if (used == v.size()) return n;
  } catch (const std::exception&) {
  }
  throw InputError(fmt::format("resume: meta '{}' is '{}', not a count", k, v));
}

}  // namespace

// The JSON of the settings, in this file only: the options that change the
// numbers, by their field names (doubles at full precision: the json library
// writes them round-trip exact). The macro's from_json is not used.
NLOHMANN_JSON_SERIALIZE_ENUM(Absorption, {{Absorption::Weight, "weight"}, {Absorption::Analog, "analog"}})
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(PhotonCountSettings, absorption, roulette_weight, roulette_survival, far_roulette,
                                   roulette_margin, far_length, world_radius, max_order, max_collisions, cosine_at)

std::string settings_key(const PhotonCountSettings& s) { return nlohmann::json(s).dump(); }

void add_resume_state(Image& img, const PhotonCountResult& r, const PhotonCountSettings& s) {
  const size_t page = static_cast<size_t>(img.width) * img.height;
  const std::vector<double>& v = r.state.values;
  const size_t pages = page ? (v.size() + page - 1) / page : 0;
  for (size_t q = 0; q < pages; ++q) {
    std::vector<float>* parts[3];
    for (int k = 0; k < 3; ++k) parts[k] = &img.add_channel(channel_name(q, k));  // stable: img.data is a deque
    for (size_t i = 0; i < page; ++i) {
      const size_t at = q * page + i;
      const uint64_t bits = at < v.size() ? std::bit_cast<uint64_t>(v[at]) : 0;
      (*parts[0])[i] = static_cast<float>(bits >> 42);
      (*parts[1])[i] = static_cast<float>((bits >> 21) & kMask21);
      (*parts[2])[i] = static_cast<float>(bits & kMask21);
    }
  }
  // insert_or_assign with std::string values: GCC 12 warns falsely (-Wrestrict,
  // bug 105329) on assigning a string literal into a map entry at -O3.
  const std::map<std::string, std::string> meta = {{"pc.version", std::string(kPhotonCountVersion)},
                                                   {"pc.settings", settings_key(s)},
                                                   {"pc.next_photon", std::to_string(r.state.next_photon)},
                                                   {"pc.batch_photons", std::to_string(r.state.batch_photons)},
                                                   {"pc.state_values", std::to_string(v.size())}};
  for (const auto& [k, val] : meta) img.meta.insert_or_assign(k, val);
}

PhotonCountState read_resume_state(const Image& img, const Scene& scene, const PhotonCountSettings& s) {
  auto get = [&](const std::string& k) { return meta_or_missing(img, k); };
  if (get("method") != "photon_count")
    throw InputError(fmt::format("resume: the file was made by '{}', not photon_count", get("method")));
  if (get("pc.version") != kPhotonCountVersion)
    throw InputError(fmt::format("resume: the file is from photon_count version {}, this is version {}",
                                 get("pc.version"), kPhotonCountVersion));
  if (get("seed") != std::to_string(s.seed))
    throw InputError(fmt::format("resume: the file used --seed {}, this run --seed {}", get("seed"), s.seed));
  if (get("scene") != scene.effective.dump())
    throw InputError("resume: the file's effective scene differs from this run's (scene file or --set changed)");
  if (get("pc.settings") != settings_key(s))
    throw InputError(fmt::format("resume: the file's options {} differ from this run's {}", get("pc.settings"),
                                 settings_key(s)));
  // Files from before --tally have no "tallies" and hold every tally.
  const std::string tallies = img.meta.count("tallies") ? get("tallies") : Tallies{}.names();
  if (tallies != s.tallies.names())
    throw InputError(fmt::format("resume: the file tallied '{}', this run asks for --tally {}", tallies,
                                 s.tallies.names()));
  if (img.width != scene.psi.nr || img.height != scene.psi.nz)
    throw InputError(fmt::format("resume: the file is {} x {}, the grid is {} x {}", img.width, img.height,
                                 scene.psi.nr, scene.psi.nz));
  PhotonCountState st;
  st.next_photon = parse_count(img, "pc.next_photon");
  st.batch_photons = parse_count(img, "pc.batch_photons");
  const uint64_t n = parse_count(img, "pc.state_values");
  const size_t page = static_cast<size_t>(img.width) * img.height;
  if (page == 0 || n > 1000000000ull) throw InputError(fmt::format("resume: {} state values is not plausible", n));
  st.values.resize(n);
  for (size_t q = 0; q * page < n; ++q) {
    const std::vector<float>* parts[3];
    for (int k = 0; k < 3; ++k) {
      if (img.channel_index(channel_name(q, k)) < 0)
        throw InputError(fmt::format("resume: the file lacks channel '{}'", channel_name(q, k)));
      parts[k] = &img.channel(channel_name(q, k));
    }
    for (size_t i = 0; i < page && q * page + i < n; ++i) {
      uint64_t bits = 0;
      for (int k = 0; k < 3; ++k) {
        const float f = (*parts[k])[i];
        if (!(f >= 0 && f < (k == 0 ? 4194304.0f : 2097152.0f)) || f != std::floor(f))
          throw InputError(fmt::format("resume: channel '{}' is corrupt", channel_name(q, k)));
        bits = (bits << (k == 0 ? 0 : 21)) | static_cast<uint64_t>(f);
      }
      st.values[q * page + i] = std::bit_cast<double>(bits);
    }
  }
  return st;
}

}  // namespace bs::pc
