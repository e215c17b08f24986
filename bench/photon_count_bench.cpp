// Efficiency of photon_count on the scene of issue 4: a slab of 10 mean free
// paths (sigma_t = 1, z in [0, 10]), albedo 0.95, Henyey-Greenstein g = 0.9,
// pencil beam entering at the origin along +z, 100 x 100 bins (z_max = 10,
// r_max = 5), weight absorption, 2 threads.
//
// Efficiency per bin (issue 19 part 4) = 1 / (relative variance x CPU seconds)
// = psi^2 / (se^2 x CPU seconds), with se from the batches: what one CPU-second
// buys in a bin, whatever the estimator. Reported for photon_count with every
// tally (the default), with --tally psi and --tally moments (M0 per plane: it
// has no psi), and for the baseline of this file: an analog collision
// estimator of the same psi, run in the same process. The configurations run
// one after another in each round (alternated), with the same seed in a round,
// so the psi of --tally psi is checked bit for bit against the full run's.
// --tally direct scores only each photon's first flight (one piece in ~17):
// its time is about that of the bare walk, the part a multi-photon SIMD walk
// could speed up (the scoring of the pieces it could not).
//   bench_photon_count [--photons N] [--analog-photons M] [--rounds R] [--threads T]
//                      [--absorption weight|analog] [--set k=v ...] [--csv FILE]
#include <fmt/format.h>
#include <sys/resource.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>

#include "core/util/fileio.h"
#include "core/util/parallel.h"
#include "core/util/progress.h"
#include "core/util/rng.h"
#include "core/scene/scene.h"
#include "photon_count/batch_tally.h"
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

// ---- Baseline: the analog collision estimator (not part of photon_count) ----
// Unit-weight photons, absorption by termination, no roulette, scattering by
// the scene's phase function (sample_theta, azimuth by cos/sin). The light in
// flight collides at the rate sigma_t per unit length, so a collision in bin
// V_b ends a flight of scattered light (order >= 1 before it) scores
// 1 / (sigma_t V_b) to psi_b: an unbiased estimate of the bin-volume average
// of the same fluence photon_count's psi is. Standard errors from 64 batches,
// as photon_count's. Its own random stream (Sampler(seed, i, 1)).
// Constant density, beam at the origin along +z, layers along z only (the
// bench's scene): anything else is refused rather than estimated wrongly.
bs::pc::Tally analog_collision_psi(const bs::Scene& sc, uint64_t photons, uint64_t seed) {
  const bs::DensityProfile& rho = sc.medium.density;
  const bs::BeamLight& beam = sc.beams.at(static_cast<size_t>(sc.psi.beam));
  if (rho.kind != bs::DensityProfile::Kind::Constant || rho.axis.z != 1.0 || !beam.is_delta() ||
      beam.position().x != 0 || beam.position().y != 0 || beam.position().z != 0 || beam.direction().z != 1.0)
    throw std::runtime_error("analog baseline: needs constant density along z and a pencil beam at 0 along +z");
  const int nz = sc.psi.nz, nr = sc.psi.nr;
  const double sigma = sc.medium.sigma_t * rho.rho0, albedo = sc.medium.albedo();  // 1/length
  const double inv_dz = nz / sc.psi.z_max, inv_dr = nr / sc.psi.r_max, r_max2 = sc.psi.r_max * sc.psi.r_max;
  const size_t bins = static_cast<size_t>(nz) * nr;
  const uint64_t per_batch = std::max<uint64_t>(1, (photons + 63) / 64);
  const uint64_t n_batches = (photons + per_batch - 1) / per_batch;
  std::vector<std::vector<double>> counts(n_batches, std::vector<double>(bins));
  bs::parallel_for(n_batches, [&](size_t b) {
    std::vector<double>& c = counts[b];
    for (uint64_t i = b * per_batch; i < std::min(photons, (b + 1) * per_batch); ++i) {
      bs::Sampler s(seed, i, 1);
      bs::Vec3 p(0, 0, 0), d(0, 0, 1);
      for (int order = 0;; ++order) {
        p += d * (-std::log(1.0 - s.next()) / sigma);
        if (p.z < rho.h_min || p.z > rho.h_max) break;  // left the slab
        const double r2 = p.x * p.x + p.y * p.y;
        if (order >= 1 && p.z >= 0 && p.z < sc.psi.z_max && r2 < r_max2) {
          const int iz = std::min(nz - 1, static_cast<int>(p.z * inv_dz));
          const int jr = std::min(nr - 1, static_cast<int>(std::sqrt(r2) * inv_dr));
          c[static_cast<size_t>(iz) * nr + jr] += 1.0;
        }
        if (s.next() >= albedo) break;  // absorbed
        const double theta = sc.phase->sample_theta(s), phi = 2 * bs::kPi * s.next();
        const bs::Frame f(d);
        d = normalize(f.u * (std::sin(theta) * std::cos(phi)) + f.v * (std::sin(theta) * std::sin(phi)) +
                      f.w * std::cos(theta));
      }
    }
  });
  bs::pc::BatchMoments m(bins);
  for (uint64_t b = 0; b < n_batches; ++b)
    m.add(counts[b].data(), nullptr, static_cast<double>(std::min(photons, (b + 1) * per_batch) - b * per_batch));
  bs::pc::Tally t;
  t.mean.resize(bins);
  t.se.resize(bins);
  const double dr = sc.psi.r_max / nr, dz = sc.psi.z_max / nz;
  for (size_t k = 0; k < bins; ++k) {
    const double j = static_cast<double>(k % static_cast<size_t>(nr));
    const double scale = beam.power() / (sigma * bs::kPi * dr * dr * (2 * j + 1) * dz);  // per collision, W/m^2
    t.mean[k] = m.mean(k) * scale;
    t.se[k] = m.se(k) * scale;
  }
  return t;
}

// Efficiency per element, 1 / (relative variance x CPU s); 0 where there is no estimate (mean or se 0).
std::vector<double> efficiency(const bs::pc::Tally& t, double cpu) {
  std::vector<double> e(t.mean.size());
  for (size_t k = 0; k < e.size(); ++k)
    e[k] = t.mean[k] != 0 && t.se[k] > 0 ? t.mean[k] * t.mean[k] / (t.se[k] * t.se[k] * cpu) : 0.0;
  return e;
}

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  const size_t k = std::min(v.size() - 1, static_cast<size_t>(q * static_cast<double>(v.size())));
  std::nth_element(v.begin(), v.begin() + static_cast<long>(k), v.end());
  return v[k];
}

struct Config {
  Config(const char* n, const char* t) : name(n), tally(t) {}
  const char* name;
  const char* tally;  // --tally, or nullptr for the analog baseline
  std::vector<double> cpu;
  std::vector<std::vector<double>> eff;     // per round, per bin: psi (empty without it)
  std::vector<std::vector<double>> eff_m0;  // per round, per plane: M0 (empty without moments)
};

struct Options {
  uint64_t photons = 2000000, analog_photons = 0;  // analog 0 = photons
  int threads = 2, rounds = 3;
  std::string absorption = "weight", csv;
  std::vector<std::string> sets;
};

// The scene (see the top of this file), with --set overrides.
bs::Scene bench_scene(const std::vector<std::string>& sets) {
  const nlohmann::json j = {
      {"name", "photon_count benchmark (issue 4)"},
      {"medium", {{"sigma_t", 1.0}, {"albedo", 0.95}, {"slab", {{"z0", 0.0}, {"z1", 10.0}}}}},
      {"phase", {{"type", "henyey_greenstein"}, {"g", 0.9}}},
      {"beams", {{{"position", {0, 0, 0}}, {"direction", {0, 0, 1}}, {"B_l", 0}, {"power", 1}}}},
      {"psi", {{"beam", 0}, {"z_max", 10}, {"nz", 100}, {"r_max", 5}, {"nr", 100}}}};
  return bs::parse_scene(j, "bench", ".", sets);
}

// What one configuration's run estimated.
struct Estimate {
  bs::pc::Tally psi, m0;
  uint64_t photons = 0;
  double collisions = 0;  // per photon (photon_count only)
};

Estimate run_config(const Config& c, const bs::Scene& scene, const Options& o, uint64_t seed) {
  Estimate e;
  if (!c.tally) {
    e.photons = o.analog_photons;
    e.psi = analog_collision_psi(scene, e.photons, seed);
    return e;
  }
  bs::pc::PhotonCountSettings s;
  s.photons = e.photons = o.photons;
  s.threads = o.threads;
  s.seed = seed;
  s.tallies = bs::pc::Tallies::parse(c.tally);
  s.absorption = o.absorption == "analog" ? bs::pc::Absorption::Analog : bs::pc::Absorption::Weight;
  bs::pc::PhotonCountResult r = bs::pc::count_photons(scene, s);
  e.collisions = r.total("collisions");
  e.psi = std::move(r.psi);
  e.m0 = std::move(r.M0);
  return e;
}

// Every configuration once per round, alternated, the same seed in a round.
// Returns whether --tally psi and --tally moments gave the full run's psi and
// M0 bit for bit; last_psi is the full run's psi of the last round.
bool run_rounds(std::vector<Config>& configs, const bs::Scene& scene, const Options& o, std::vector<double>& last_psi) {
  std::vector<double> last_m0;  // the full run's of this round
  bool identical = true;
  for (int round = 0; round < o.rounds; ++round) {
    const uint64_t seed = static_cast<uint64_t>(round + 1);
    for (Config& c : configs) {
      const double c0 = cpu_seconds(), w0 = bs::now_seconds();
      const Estimate e = run_config(c, scene, o, seed);
      const double cpu = cpu_seconds() - c0, wall = bs::now_seconds() - w0;
      c.cpu.push_back(cpu);
      c.eff.push_back(efficiency(e.psi, cpu));
      c.eff_m0.push_back(efficiency(e.m0, cpu));
      const std::string tally = c.tally ? c.tally : "";
      if (tally == "all") last_psi = e.psi.mean, last_m0 = e.m0.mean;
      if (tally == "psi") identical = identical && e.psi.mean == last_psi;
      if (tally == "moments") identical = identical && e.m0.mean == last_m0;
      fmt::print("round {} {:<26}: {} photons, {:.3f} s wall, {:.3f} s CPU ({:.3f} M photons per CPU-second){}\n",
                 round, c.name, e.photons, wall, cpu, static_cast<double>(e.photons) / cpu / 1e6,
                 e.collisions > 0 ? fmt::format(", {:.2f} collisions/photon", e.collisions) : "");
    }
  }
  return identical;
}

// Per bin (or plane): the median over rounds of a configuration's efficiency.
std::vector<double> per_bin_median(const Config& c, bool planes = false) {
  const auto& eff = planes ? c.eff_m0 : c.eff;
  std::vector<double> m(eff[0].size());
  for (size_t k = 0; k < m.size(); ++k) {
    std::vector<double> v;
    for (const auto& e : eff) v.push_back(e[k]);
    m[k] = quantile(v, 0.5);
  }
  return m;
}

void print_row(const char* name, const std::vector<double>& v) {
  fmt::print("  {:<26} {:10.4g} {:10.4g} {:10.4g}\n", name, quantile(v, 0.25), quantile(v, 0.5), quantile(v, 0.75));
}

void print_times(const std::vector<Config>& configs, int rounds) {
  const double cpu_full = quantile(configs[0].cpu, 0.5);
  fmt::print("\nmedian CPU seconds over {} rounds (time relative to full):\n", rounds);
  for (const Config& c : configs) {
    const double t = quantile(c.cpu, 0.5);
    fmt::print("  {:<26} {:8.3f} s  x{:.3f}\n", c.name, t, t / cpu_full);
  }
}

// Quantiles over the bins both photon_count (full) and the baseline estimate.
void print_psi_efficiency(const std::vector<double>& e_full, const std::vector<double>& e_psi,
                          const std::vector<double>& e_an) {
  std::vector<double> full, psi, an, ratio_full, ratio_psi;
  size_t no_analog = 0;
  for (size_t k = 0; k < e_full.size(); ++k) {
    if (!(e_full[k] > 0)) continue;
    if (!(e_an[k] > 0)) {
      ++no_analog;
      continue;
    }
    full.push_back(e_full[k]);
    psi.push_back(e_psi[k]);
    an.push_back(e_an[k]);
    ratio_full.push_back(e_full[k] / e_an[k]);
    ratio_psi.push_back(e_psi[k] / e_an[k]);
  }
  fmt::print("\nefficiency per bin of psi, 1/(rel. variance x CPU s), over the {} bins both estimate "
             "({} more bins have no analog collision):\n  {:<26} {:>10} {:>10} {:>10}\n",
             full.size(), no_analog, "", "q25", "median", "q75");
  print_row("full (default)", full);
  print_row("--tally psi", psi);
  print_row("analog collision baseline", an);
  print_row("full / analog, per bin", ratio_full);
  print_row("psi / analog, per bin", ratio_psi);
}

// M0 per plane, full against moments only.
void print_m0_efficiency(const std::vector<double>& p_full, const std::vector<double>& p_mom) {
  std::vector<double> m_full, m_mom, m_ratio;
  for (size_t i = 0; i < p_full.size(); ++i)
    if (p_full[i] > 0 && p_mom[i] > 0) {
      m_full.push_back(p_full[i]);
      m_mom.push_back(p_mom[i]);
      m_ratio.push_back(p_mom[i] / p_full[i]);
    }
  fmt::print("\nefficiency per plane of M0 (scattered light, whole plane; the same numbers in both runs):\n");
  print_row("full (default)", m_full);
  print_row("--tally moments", m_mom);
  print_row("moments / full, per plane", m_ratio);
}

void write_csv(const std::string& path, int nr, const std::vector<double>& psi, const std::vector<double>& e_full,
               const std::vector<double>& e_psi, const std::vector<double>& e_an) {
  std::string text = "i,j,psi,eff_full,eff_psi,eff_analog\n";
  for (size_t k = 0; k < e_full.size(); ++k)
    text += fmt::format("{},{},{:.17g},{:.6g},{:.6g},{:.6g}\n", k / static_cast<size_t>(nr),
                        k % static_cast<size_t>(nr), psi[k], e_full[k], e_psi[k], e_an[k]);
  bs::atomic_write_text(path, text);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"bench_photon_count: efficiency per bin of photon_count against an analog collision estimator"};
  Options o;
  app.add_option("--photons", o.photons, "Photons per photon_count run")->capture_default_str();
  app.add_option("--analog-photons", o.analog_photons, "Photons of the analog baseline (0 = --photons)");
  app.add_option("--threads", o.threads, "Worker threads")->capture_default_str();
  app.add_option("--rounds", o.rounds, "Rounds of every configuration, alternated")->capture_default_str();
  app.add_option("--absorption", o.absorption, "weight | analog (photon_count's)")
      ->check(CLI::IsMember({"weight", "analog"}));
  app.add_option("--set", o.sets, "Override a scene field");
  app.add_option("--csv", o.csv, "Write the efficiency of every bin (last round) to this file");
  CLI11_PARSE(app, argc, argv);
  if (o.analog_photons == 0) o.analog_photons = o.photons;
  const bs::Scene scene = bench_scene(o.sets);
  const bs::ThreadLimit limit(o.threads);
  std::vector<Config> configs = {{"full (default)", "all"},
                                 {"--tally psi", "psi"},
                                 {"--tally moments", "moments"},
                                 {"--tally direct (~bare walk)", "direct"},
                                 {"analog collision baseline", nullptr}};
  std::vector<double> last_psi;
  const bool identical = run_rounds(configs, scene, o, last_psi);
  const std::vector<double> e_full = per_bin_median(configs[0]), e_psi = per_bin_median(configs[1]),
                            e_an = per_bin_median(configs[4]);
  print_times(configs, o.rounds);
  print_psi_efficiency(e_full, e_psi, e_an);
  print_m0_efficiency(per_bin_median(configs[0], true), per_bin_median(configs[2], true));
  fmt::print("\n--tally psi and --tally moments give the full run's psi and M0 bit for bit: {}\n",
             identical ? "yes" : "NO");
  if (!o.csv.empty()) write_csv(o.csv, scene.psi.nr, last_psi, e_full, e_psi, e_an);
  return identical ? 0 : 1;
}
