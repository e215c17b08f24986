#include "photon_count_method.h"

#include <beamshaft/version.h>
#include <fmt/format.h>

#include "core/util/error.h"
#include "photon_count.h"
#include "photon_output.h"
#include "resume_state.h"

namespace bs::pc {
namespace {

class PhotonCountMethod final : public bs::Method {
 public:
  explicit PhotonCountMethod(const Tallies& t) : tallies_(t) {}
  std::string name() const override { return "photon_count"; }
  bool produces_psi() const override { return true; }
  bool deterministic() const override { return false; }
  // A reduced output must not share a cache key with a full one (its channels differ).
  std::string version() const override {
    const std::string v = kPhotonCountVersion;
    return tallies_.all() ? v : v + " tally=" + tallies_.names();
  }

  RunResult run(const Scene& scene, const RunSettings& rs) const override {
    if (rs.resume) throw InputError("photon_count: the Method does not resume; use the photon_count tool's --resume");
    PhotonCountSettings s;
    s.photons = rs.samples > 0 ? rs.samples : 1000000;
    s.seed = rs.seed;
    s.threads = 0;  // the caller installs the ThreadLimit (core/estimator.h)
    s.quiet = rs.quiet;
    s.time_limit = rs.time_limit;
    s.tallies = tallies_;
    const PhotonCountResult r = count_photons(scene, s);
    if (const std::string w = walk_cap_warning(r); !w.empty()) fmt::print(stderr, "{}\n", w);
    RunResult out;
    out.out = to_image(r);
    // insert_or_assign with std::string values: GCC 12 warns falsely (-Wrestrict,
    // bug 105329) on assigning string literals into map entries at -O3.
    const std::map<std::string, std::string> common = {
        {"scene", scene.effective.dump()},      {"derived", scene.derived().dump()},
        {"seed", std::to_string(rs.seed)},      {"tool", name()},
        {"method", name()},                     {"code_version", std::string(kCodeVersion)},
        {"wall_time_s", std::to_string(r.seconds)}, {"preprocess_s", std::string(1, '0')},
        {"samples", std::to_string(r.photons)}};
    for (const auto& [k, v] : common) out.out.meta.insert_or_assign(k, v);
    out.run_seconds = r.seconds;
    out.samples_done = r.photons;
    out.interrupted = r.interrupted;
    return out;
  }

 private:
  Tallies tallies_;
};

}  // namespace

std::unique_ptr<bs::Method> make_photon_count_method(const Tallies& tallies) {
  return std::make_unique<PhotonCountMethod>(tallies);
}

}  // namespace bs::pc
