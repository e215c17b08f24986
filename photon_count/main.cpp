// photon_count: the photon-counting ground truth for Psi(z, r).
//   photon_count SCENE.json --photons N | --rel-error E [--seed S] [--threads T]
//                [--set key=value ...] [--out FILE.exr] [--resume FILE.exr]
//                [--tally psi,orders,direct,moments | all]
// writes FILE.exr (channels of photon_output.h, and the reduction state of
// resume_state.h), FILE.json (grid conventions, moments, totals, effective
// scene, photon count) and FILE.csv (moments). --tally chooses what is scored
// and written (default all); without moments no CSV is written and an old
// FILE.csv is removed, so that it cannot pass for this run's.
// After SIGINT/SIGTERM it writes what is done (the whole batches), with the true
// photon count, and exits 130; --resume FILE.exr continues such a file (or a
// finished one, to more photons) to exactly what one uninterrupted run gives.
// The three outputs are written and verified before any replaces an old file
// (a full disk changes none of them); a non-finite value in the image writes
// FILE.nonfinite.exr instead and exits 3 (core/util/output_check.h).
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <filesystem>
#include <beamshaft/version.h>

#include "core/cli.h"
#include "core/util/error.h"
#include "core/util/fileio.h"
#include "core/util/interrupt.h"
#include "core/util/output_check.h"
#include "core/util/parallel.h"
#include "photon_count.h"
#include "photon_output.h"
#include "resume_state.h"

namespace {

using bs::pc::PhotonCountResult;
using bs::pc::PhotonCountState;
using nlohmann::json;

// The command line: the shared options, then photon_count's own.
struct ToolOptions {
  bs::CommonOptions common;
  bs::pc::PhotonCountSettings s;  // completed by settle() once the scene is read
  uint64_t photons = 0;           // 0 = the default of settle()
  std::string absorption = "weight", tally = "all", resume;
  bool no_far = false;
};

void add_options(CLI::App& app, ToolOptions& t) {
  bs::pc::PhotonCountSettings& s = t.s;
  bs::add_common_options(app, t.common, "photon_count.exr");
  app.add_option("--photons", t.photons, "Photons to trace (with --rel-error: the cap; default 1e6, or 1e11 with --rel-error)")
      ->check(CLI::Range(uint64_t{0}, uint64_t{100000000000}));  // 1e11: days of work; beyond is a typo
  app.add_option("--rel-error", s.rel_error, "Stop once the median relative se of psi over the inner bins is <= E");
  app.add_option("--absorption", t.absorption, "weight (implicit capture) | analog (termination)")
      ->check(CLI::IsMember({"weight", "analog"}))->capture_default_str();
  app.add_option("--max-order", s.max_order, "End photons after this many scatterings (0 = never; counted in totals)");
  app.add_option("--batch", s.batch_photons, "Photons per batch (0 = automatic)");
  app.add_option("--cosine-at", s.cosine_at, "Path lengths for the mean-cosine diagnostic (comma separated)")
      ->delimiter(',');
  app.add_option("--world-radius", s.world_radius, "End the medium at a sphere of this radius about the beam (0 = none)");
  app.add_flag("--no-far-roulette", t.no_far, "No distance roulette far outside the grid (walks must end otherwise)");
  app.add_option("--far-length", s.far_length, "Length scale of the distance roulette (<= 0: margin / 4)");
  app.add_option("--time", s.time_limit, "Stop after this many seconds (checked between batch waves and inside walks)");
  app.add_option("--max-collisions", s.max_collisions,
                 "End a walk at this many collisions (counted: totals walk_capped, meta walk_cap)")
      ->capture_default_str();
  app.add_option("--tally", t.tally,
                 "What to score, comma separated: psi (scattered fluence), orders (order1..order4plus), direct, "
                 "moments (plane crossings, CSV), or all; the rest costs nothing and is not written")
      ->capture_default_str();
  app.add_option("--resume", t.resume,
                 "Continue a partial (or finished) output of the same scene, seed and options to --photons in all");
}

// The settings from the parsed options, validated against the scene.
void settle(const CLI::App& app, ToolOptions& t, const bs::Scene& scene) {
  bs::pc::PhotonCountSettings& s = t.s;
  s.photons = t.photons > 0 ? t.photons : (s.rel_error > 0 ? 100000000000ull : 1000000ull);
  if (app.count("--photons") && t.photons == 0) throw bs::InputError("--photons: must be at least 1");
  s.far_roulette = !t.no_far;
  s.seed = t.common.seed;
  s.threads = t.common.threads;
  s.quiet = t.common.quiet;
  s.absorption = t.absorption == "analog" ? bs::pc::Absorption::Analog : bs::pc::Absorption::Weight;
  s.tallies = bs::pc::Tallies::parse(t.tally);
  bs::pc::validate(scene, s);
}

// What --resume continues: the file's state and the wall time its runs took.
struct Previous {
  PhotonCountState state;
  double wall = 0;
};

Previous read_previous(const ToolOptions& t, const bs::Scene& scene) {
  Previous p;
  if (t.resume.empty()) return p;
  const bs::Image img = bs::read_exr(t.resume);
  p.state = bs::pc::read_resume_state(img, scene, t.s);
  const auto it = img.meta.find("wall_time_s");
  if (it != img.meta.end()) p.wall = std::atof(it->second.c_str());
  return p;
}

// The EXR: the channels, the resume state, and the metadata of every output.
bs::Image output_image(const PhotonCountResult& r, const ToolOptions& t, const bs::Scene& scene, double wall) {
  bs::Image img = bs::pc::to_image(r);
  bs::pc::add_resume_state(img, r, t.s);
  for (const auto& [k, v] : bs::common_metadata(scene, t.common, "photon_count")) img.meta[k] = v;
  img.meta["method"] = "photon_count";
  img.meta["wall_time_s"] = fmt::format("{}", wall);
  img.meta["preprocess_s"] = "0";
  img.meta["samples"] = std::to_string(r.photons);
  img.meta["interrupted"] = r.interrupted ? "true" : "false";
  return img;
}

// FILE.json: the run's settings, grid conventions, totals and (if tallied) moments.
json output_json(const PhotonCountResult& r, const ToolOptions& t, const bs::Scene& scene, const Previous& prev,
                 double wall) {
  const bs::pc::PhotonCountSettings& s = t.s;
  json j = {{"tool", "photon_count"},
            {"code_version", bs::kCodeVersion},
            {"scene_file", scene.source},
            {"scene", scene.effective},
            {"derived", scene.derived()},
            {"seed", t.common.seed},
            {"threads", t.common.threads},
            {"photons", r.photons},
            {"photons_requested", s.photons},
            {"rel_error_target", s.rel_error},
            {"absorption", t.absorption},
            {"max_order", s.max_order},
            {"world_radius", s.world_radius},
            {"far_roulette", s.far_roulette},
            {"far_length", s.far_length},
            {"batch_photons", r.state.batch_photons},
            {"interrupted", r.interrupted},
            {"time_limit_reached", r.time_limit_reached},
            {"walk_cap", bs::pc::walk_cap_json(r)},
            {"wall_time_s", wall},
            {"resumed_from", t.resume.empty() ? json(nullptr) : json(prev.state.next_photon)},
            {"tallies", r.tallies.names()},
            {"grid", bs::pc::grid_json(r.grid)},
            {"totals", bs::pc::totals_json(r)}};
  if (r.tallies.moments) j["moments"] = bs::pc::moments_json(r);
  if (!s.cosine_at.empty()) j["mean_cosine"] = bs::pc::mean_cosine_json(r, s.cosine_at);
  return j;
}

// The three outputs replaced together (or none); without moments an old CSV
// beside them would read as this run's, so it goes (best effort).
void write_outputs(const bs::Image& img, const json& j, const PhotonCountResult& r, const std::string& out) {
  const std::string json_path = bs::pc::sibling_path(out, ".json"), csv_path = bs::pc::sibling_path(out, ".csv");
  bs::OutputSet outputs;
  outputs.add(out, bs::byte_view(bs::encode_exr(img, out)));
  outputs.add(json_path, j.dump(2) + "\n");
  if (r.tallies.moments) outputs.add(csv_path, bs::pc::moments_csv(r));
  outputs.commit();
  std::error_code ec;
  if (!r.tallies.moments) std::filesystem::remove(csv_path, ec);
}

int run(const CLI::App& app, ToolOptions& t) {
  const bs::CommonOptions& o = t.common;
  const bs::Scene scene = bs::load_common(o);
  if (o.dump_scene) {
    fmt::print("{}\n", scene.effective.dump(2));
    return 0;
  }
  settle(app, t, scene);
  const Previous prev = read_previous(t, scene);
  for (const std::string& f : {o.out, bs::pc::sibling_path(o.out, ".json"), bs::pc::sibling_path(o.out, ".csv")})
    bs::check_writable(f);
  bs::install_interrupt_handler();
  const bs::ThreadLimit limit(o.threads);
  const PhotonCountResult r = bs::pc::count_photons(scene, t.s, t.resume.empty() ? nullptr : &prev.state);
  const double wall = prev.wall + r.seconds;  // over every run of this output
  const bs::Image img = output_image(r, t, scene, wall);
  bs::require_finite_output(img, o.out);
  const json j = output_json(r, t, scene, prev, wall);
  if (const std::string w = bs::pc::walk_cap_warning(r); !w.empty()) fmt::print(stderr, "{}\n", w);
  write_outputs(img, j, r, o.out);
  const uint64_t this_run = r.photons - prev.state.next_photon;
  if (!o.quiet)
    fmt::print(stderr, "photon_count: {} photons ({} in this run) in {:.2f} s ({:.3g} photons/s); energy balance residual {:.3g}\n",
               r.photons, this_run, r.seconds, this_run / std::max(r.seconds, 1e-9), r.energy_balance());
  return r.interrupted ? 130 : 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"photon_count: photon-counting reference of Psi(z, r) on the scene's cylindrical grid"};
  ToolOptions t;
  add_options(app, t);
  if (const int rc = bs::parse_cli(app, argc, argv, "photon_count"); rc >= 0) return rc;
  return bs::run_tool("photon_count", [&] { return run(app, t); });
}
