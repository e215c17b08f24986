// Photons per second of photon_count on the scene of issue 4: a slab of 10
// mean free paths (sigma_t = 1, z in [0, 10]), albedo 0.95, Henyey-Greenstein
// g = 0.9, pencil beam entering at the origin along +z, 100 x 100 bins
// (z_max = 10, r_max = 5), every tally on (fluence by order, direct, plane moments).
//   bench_photon_count [--photons N] [--threads T] [--absorption weight|analog] [--set k=v ...]
#include <fmt/format.h>

#include <sys/resource.h>

#include <CLI/CLI.hpp>

#include "core/parallel.h"
#include "core/scene.h"
#include "photon_count/photon_count.h"

namespace {
// CPU seconds of this process (all threads): on a machine shared with other
// jobs the wall-clock rate understates the code's speed, so both are reported.
double cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"bench_photon_count: photons per second of the photon-counting estimator"};
  uint64_t photons = 4000000;
  int threads = 2, repeats = 3;
  std::string absorption = "weight";
  std::vector<std::string> sets;
  app.add_option("--photons", photons, "Photons per run")->capture_default_str();
  app.add_option("--threads", threads, "Worker threads")->capture_default_str();
  app.add_option("--repeats", repeats, "Runs; the best is reported")->capture_default_str();
  app.add_option("--absorption", absorption, "weight | analog")->check(CLI::IsMember({"weight", "analog"}));
  app.add_option("--set", sets, "Override a scene field");
  CLI11_PARSE(app, argc, argv);
  const nlohmann::json j = {
      {"name", "photon_count benchmark (issue 4)"},
      {"medium", {{"sigma_t", 1.0}, {"albedo", 0.95}, {"slab", {{"z0", 0.0}, {"z1", 10.0}}}}},
      {"phase", {{"type", "henyey_greenstein"}, {"g", 0.9}}},
      {"beams", {{{"position", {0, 0, 0}}, {"direction", {0, 0, 1}}, {"B_l", 0}, {"power", 1}}}},
      {"psi", {{"beam", 0}, {"z_max", 10}, {"nz", 100}, {"r_max", 5}, {"nr", 100}}}};
  const bs::Scene scene = bs::parse_scene(j, "bench", ".", sets);
  bs::pc::PhotonCountSettings s;
  s.photons = photons;
  s.threads = threads;
  s.absorption = absorption == "analog" ? bs::pc::Absorption::Analog : bs::pc::Absorption::Weight;
  double best = 0, best_cpu = 0;
  for (int k = 0; k < repeats; ++k) {
    s.seed = static_cast<uint64_t>(k + 1);
    const double c0 = cpu_seconds();
    const bs::pc::PhotonCountResult r = bs::pc::count_photons(scene, s);
    const double cpu = cpu_seconds() - c0;
    const double rate = static_cast<double>(r.photons) / r.seconds, rate_cpu = static_cast<double>(r.photons) / cpu;
    best = std::max(best, rate);
    best_cpu = std::max(best_cpu, rate_cpu);
    fmt::print("run {}: {} photons in {:.3f} s wall, {:.3f} s CPU = {:.3f} M photons/s wall on {} threads, "
               "{:.3f} M photons per CPU-second; {:.2f} collisions/photon; escaped z0 {:.4f}, z1 {:.4f}, "
               "absorbed {:.4f}, balance residual {:.2g}\n",
               k, r.photons, r.seconds, cpu, rate / 1e6, threads, rate_cpu / 1e6, r.total("collisions"),
               r.total("escaped_z0"), r.total("escaped_z1"), r.total("absorbed"), r.energy_balance());
  }
  fmt::print("best: {:.3f} M photons/s wall on {} threads; {:.3f} M photons per CPU-second, i.e. {:.3f} M photons/s "
             "on {} idle cores (absorption {})\n",
             best / 1e6, threads, best_cpu / 1e6, best_cpu * threads / 1e6, threads, absorption);
  return 0;
}
