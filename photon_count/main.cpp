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
// FILE.nonfinite.exr instead and exits 3 (core/output_check.h).
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <filesystem>
#include <beamshaft/version.h>

#include "core/cli.h"
#include "core/error.h"
#include "core/fileio.h"
#include "core/interrupt.h"
#include "core/output_check.h"
#include "core/parallel.h"
#include "photon_count.h"
#include "photon_output.h"
#include "resume_state.h"

int main(int argc, char** argv) {
  CLI::App app{"photon_count: photon-counting reference of Psi(z, r) on the scene's cylindrical grid"};
  bs::CommonOptions o;
  bs::add_common_options(app, o, "photon_count.exr");
  bs::pc::PhotonCountSettings s;
  uint64_t photons = 0;
  std::string absorption = "weight";
  app.add_option("--photons", photons, "Photons to trace (with --rel-error: the cap; default 1e6, or 1e11 with --rel-error)")
      ->check(CLI::Range(uint64_t{0}, uint64_t{100000000000}));  // 1e11: days of work; beyond is a typo
  app.add_option("--rel-error", s.rel_error, "Stop once the median relative se of psi over the inner bins is <= E");
  app.add_option("--absorption", absorption, "weight (implicit capture) | analog (termination)")
      ->check(CLI::IsMember({"weight", "analog"}))->capture_default_str();
  app.add_option("--max-order", s.max_order, "End photons after this many scatterings (0 = never; counted in totals)");
  app.add_option("--batch", s.batch_photons, "Photons per batch (0 = automatic)");
  app.add_option("--cosine-at", s.cosine_at, "Path lengths for the mean-cosine diagnostic (comma separated)")
      ->delimiter(',');
  app.add_option("--world-radius", s.world_radius, "End the medium at a sphere of this radius about the beam (0 = none)");
  bool no_far = false;
  app.add_flag("--no-far-roulette", no_far, "No distance roulette far outside the grid (walks must end otherwise)");
  app.add_option("--far-length", s.far_length, "Length scale of the distance roulette (<= 0: margin / 4)");
  app.add_option("--time", s.time_limit, "Stop after this many seconds (checked between batch waves and inside walks)");
  app.add_option("--max-collisions", s.max_collisions,
                 "End a walk at this many collisions (counted: totals walk_capped, meta walk_cap)")
      ->capture_default_str();
  std::string tally = "all";
  app.add_option("--tally", tally,
                 "What to score, comma separated: psi (scattered fluence), orders (order1..order4plus), direct, "
                 "moments (plane crossings, CSV), or all; the rest costs nothing and is not written")
      ->capture_default_str();
  std::string resume;
  app.add_option("--resume", resume,
                 "Continue a partial (or finished) output of the same scene, seed and options to --photons in all");
  if (const int rc = bs::parse_cli(app, argc, argv, "photon_count"); rc >= 0) return rc;
  return bs::run_tool("photon_count", [&] {
    const bs::Scene scene = bs::load_common(o);
    if (o.dump_scene) {
      fmt::print("{}\n", scene.effective.dump(2));
      return 0;
    }
    s.photons = photons > 0 ? photons : (s.rel_error > 0 ? 100000000000ull : 1000000ull);
    if (app.count("--photons") && photons == 0) throw bs::InputError("--photons: must be at least 1");
    s.far_roulette = !no_far;
    s.seed = o.seed;
    s.threads = o.threads;
    s.quiet = o.quiet;
    s.absorption = absorption == "analog" ? bs::pc::Absorption::Analog : bs::pc::Absorption::Weight;
    s.tallies = bs::pc::Tallies::parse(tally);
    bs::pc::validate(scene, s);
    bs::pc::PhotonCountState previous;
    double wall_before = 0;
    if (!resume.empty()) {
      const bs::Image img = bs::read_exr(resume);
      previous = bs::pc::read_resume_state(img, scene, s);
      const auto it = img.meta.find("wall_time_s");
      if (it != img.meta.end()) wall_before = std::atof(it->second.c_str());
    }
    const std::string json_path = bs::pc::sibling_path(o.out, ".json"), csv_path = bs::pc::sibling_path(o.out, ".csv");
    for (const std::string& f : {o.out, json_path, csv_path}) bs::check_writable(f);
    bs::install_interrupt_handler();
    const bs::ThreadLimit limit(o.threads);
    const bs::pc::PhotonCountResult r = bs::pc::count_photons(scene, s, resume.empty() ? nullptr : &previous);
    const double wall = wall_before + r.seconds;  // over every run of this output

    bs::Image img = bs::pc::to_image(r);
    bs::pc::add_resume_state(img, r, s);
    for (const auto& [k, v] : bs::common_metadata(scene, o, "photon_count")) img.meta[k] = v;
    img.meta["method"] = "photon_count";
    img.meta["wall_time_s"] = fmt::format("{}", wall);
    img.meta["preprocess_s"] = "0";
    img.meta["samples"] = std::to_string(r.photons);
    img.meta["interrupted"] = r.interrupted ? "true" : "false";
    bs::require_finite_output(img, o.out);

    nlohmann::json j = {{"tool", "photon_count"},
                        {"code_version", bs::kCodeVersion},
                        {"scene_file", scene.source},
                        {"scene", scene.effective},
                        {"derived", scene.derived()},
                        {"seed", o.seed},
                        {"threads", o.threads},
                        {"photons", r.photons},
                        {"photons_requested", s.photons},
                        {"rel_error_target", s.rel_error},
                        {"absorption", absorption},
                        {"max_order", s.max_order},
                        {"world_radius", s.world_radius},
                        {"far_roulette", s.far_roulette},
                        {"far_length", s.far_length},
                        {"batch_photons", r.state.batch_photons},
                        {"interrupted", r.interrupted},
                        {"time_limit_reached", r.time_limit_reached},
                        {"walk_cap", bs::pc::walk_cap_json(r)},
                        {"wall_time_s", wall},
                        {"resumed_from", resume.empty() ? nlohmann::json(nullptr) : nlohmann::json(previous.next_photon)},
                        {"tallies", r.tallies.names()},
                        {"grid", bs::pc::grid_json(r.grid)},
                        {"totals", bs::pc::totals_json(r)}};
    if (r.tallies.moments) j["moments"] = bs::pc::moments_json(r);
    if (!s.cosine_at.empty()) j["mean_cosine"] = bs::pc::mean_cosine_json(r, s.cosine_at);
    if (const std::string w = bs::pc::walk_cap_warning(r); !w.empty()) fmt::print(stderr, "{}\n", w);
    bs::OutputSet outputs;
    outputs.add(o.out, bs::byte_view(bs::encode_exr(img, o.out)));
    outputs.add(json_path, j.dump(2) + "\n");
    if (r.tallies.moments) outputs.add(csv_path, bs::pc::moments_csv(r));
    outputs.commit();
    // A CSV of an earlier run beside this one would read as its moments.
    // (Best effort: the run's own files are written; a CSV that cannot be removed stays.)
    std::error_code ec;
    if (!r.tallies.moments) std::filesystem::remove(csv_path, ec);
    if (!o.quiet)
      fmt::print(stderr, "photon_count: {} photons ({} in this run) in {:.2f} s ({:.3g} photons/s); energy balance residual {:.3g}\n",
                 r.photons, r.photons - previous.next_photon, r.seconds,
                 (r.photons - previous.next_photon) / std::max(r.seconds, 1e-9), r.energy_balance());
    return r.interrupted ? 130 : 0;
  });
}
