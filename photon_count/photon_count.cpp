#include "photon_count.h"

#include <fmt/format.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <optional>

#include "batch_tally.h"
#include "core/util/error.h"
#include "core/util/interrupt.h"
#include "core/util/parallel.h"
#include "core/util/progress.h"
#include "reduction.h"
#include "transport.h"

namespace bs::pc {

const std::vector<std::string>& PhotonCountResult::total_names() {
  static const std::vector<std::string> names = {
      "launched",        "absorbed",        "escaped_z0",       "escaped_z1", "escaped_elsewhere",
      "roulette_killed", "roulette_gained", "killed_max_order", "collisions",      "walk_capped",
      "walk_capped_photons"};
  return names;
}

namespace {
size_t total_index(const std::string& name) {
  const auto& n = PhotonCountResult::total_names();
  const auto it = std::find(n.begin(), n.end(), name);
  if (it == n.end()) throw std::out_of_range("no total '" + name + "'");
  return static_cast<size_t>(it - n.begin());
}
}  // namespace

double PhotonCountResult::total(const std::string& name) const { return totals_mean.at(total_index(name)); }
double PhotonCountResult::total_se(const std::string& name) const { return totals_se.at(total_index(name)); }

double PhotonCountResult::energy_balance() const {
  const auto& t = totals_mean;
  return t[kLaunched] - (t[kAbsorbed] + t[kEscapedZ0] + t[kEscapedZ1] + t[kEscapedElsewhere] + t[kRouletteKilled] -
                         t[kRouletteGained] + t[kKilledMaxOrder] + t[kWalkCapped]);
}

std::string Tallies::names() const {
  std::string out;
  for (const auto& [on, name] : {std::pair{psi, "psi"}, {orders, "orders"}, {direct, "direct"}, {moments, "moments"}})
    if (on) {
      if (!out.empty()) out.push_back(',');
      out.append(name);  // (not a + b: GCC 12 warns falsely on it, -Wrestrict bug 105329)
    }
  return out;
}

Tallies Tallies::parse(const std::string& list) {
  Tallies t{false, false, false, false};
  size_t at = 0;
  for (;;) {
    const size_t end = std::min(list.find(',', at), list.size());
    const std::string name = list.substr(at, end - at);
    if (name == "psi") t.psi = true;
    else if (name == "orders") t.orders = true;
    else if (name == "direct") t.direct = true;
    else if (name == "moments") t.moments = true;
    else if (name == "all") t = Tallies{};
    else
      throw InputError(fmt::format("--tally: '{}' in '{}' is not a tally (comma-separated list of psi, orders, "
                                   "direct, moments, or all)",
                                   name, list));
    if (end == list.size()) return t;
    at = end + 1;
  }
}

uint64_t batch_size(const PhotonCountSettings& s) {
  if (s.batch_photons > 0) return s.batch_photons;
  if (s.rel_error > 0) return 16384;
  return std::clamp<uint64_t>((s.photons + 63) / 64, 1, 65536);
}

void validate(const Scene& scene, const PhotonCountSettings& s) {
  if (s.photons < 1) throw InputError("photons: must be at least 1");
  if (!(s.rel_error >= 0 && s.rel_error < 1)) throw InputError(fmt::format("rel-error: {} must be in [0, 1)", s.rel_error));
  if (s.rel_error > 0 && !s.tallies.psi)
    throw InputError(fmt::format("rel-error: the stop rule reads the psi tally, which --tally {} leaves out",
                                 s.tallies.names()));
  if (!(s.roulette_weight >= 0 && s.roulette_weight < 1))
    throw InputError(fmt::format("roulette weight: {} must be in [0, 1)", s.roulette_weight));
  if (!(s.roulette_survival > 0 && s.roulette_survival <= 1))
    throw InputError(fmt::format("roulette survival: {} must be in (0, 1]", s.roulette_survival));
  if (!std::isfinite(s.roulette_margin) || !std::isfinite(s.far_length))
    throw InputError("distance roulette: margin and length must be finite");
  if (!(s.world_radius >= 0 && std::isfinite(s.world_radius)))
    throw InputError(fmt::format("world radius: {} must be finite and >= 0", s.world_radius));
  if (!(s.time_limit >= 0)) throw InputError("time limit: must be >= 0");
  if (s.max_collisions < 1) throw InputError("max-collisions: must be at least 1");
  for (double c : s.cosine_at)
    if (!(c >= 0 && std::isfinite(c))) throw InputError(fmt::format("cosine-at: path length {} must be finite and >= 0", c));
  if (!std::is_sorted(s.cosine_at.begin(), s.cosine_at.end())) throw InputError("cosine-at: path lengths must be sorted");
  if (scene.psi.beam < 0 || static_cast<size_t>(scene.psi.beam) >= scene.beams.size())
    throw InputError(fmt::format("{}: psi.beam: no beam with index {}", scene.source, scene.psi.beam));
  if (!(scene.medium.sigma_t > 0)) throw InputError(fmt::format("{}: medium: sigma_t must be > 0", scene.source));
  const double bytes = 8.0 * kOrders * (static_cast<double>(scene.psi.nz) * scene.psi.nr + 2.0 * (scene.psi.nz + 1));
  if (bytes > 2e9)
    throw InputError(fmt::format("{}: psi: a {} x {} grid needs {:.1f} GB per batch buffer; photon_count allows 2 GB",
                                 scene.source, scene.psi.nz, scene.psi.nr, bytes / 1e9));
}

namespace {

// The photons of a run: batches of per_batch photons from `start` up to
// `end`, in index order.
struct BatchPlan {
  uint64_t start = 0, end = 0, per_batch = 0, batches = 0;
  uint64_t todo() const { return end > start ? end - start : 0; }
  // Photons [first, last) of batch b (counted from start).
  std::pair<uint64_t, uint64_t> range(uint64_t b) const {
    const uint64_t first = start + b * per_batch;
    return {first, std::min(end, first + per_batch)};
  }
};

// A resumed run keeps the file's batch size (and refuses another one asked for).
BatchPlan plan_batches(const PhotonCountSettings& s, const PhotonCountState* resume) {
  BatchPlan p;
  p.per_batch = batch_size(s);
  if (resume) {
    if (s.batch_photons > 0 && s.batch_photons != resume->batch_photons)
      throw InputError(fmt::format("resume: the file used batches of {} photons, this run asks for {}",
                                   resume->batch_photons, s.batch_photons));
    if (resume->batch_photons < 1) throw InputError("resume: the file's batch size is 0");
    p.per_batch = resume->batch_photons;
    p.start = resume->next_photon;
  }
  p.end = s.photons;
  p.batches = (p.todo() + p.per_batch - 1) / p.per_batch;
  return p;
}

// Batches traced at once: two per worker, fewer if their buffers would pass
// ~1 GB. (Where a run stops never depends on it: see fold_wave.)
size_t wave_size(const CylGrid& g) {
  const int concurrency = std::max(1, tbb::this_task_arena::max_concurrency());
  const size_t bins = static_cast<size_t>(g.nz) * g.nr, planes = static_cast<size_t>(g.nz) + 1;
  const double buffer_bytes = 8.0 * kOrders * (static_cast<double>(bins) + 2.0 * planes);
  return static_cast<size_t>(std::clamp(1e9 / buffer_bytes, 1.0, 2.0 * concurrency));
}

// Traces batches b0 .. b0 + nw - 1 in parallel, batch b0 + k into buffers[k];
// one that the interrupt or the deadline cut short holds fewer photons than its range.
void trace_wave(const PhotonTracer& tracer, const BatchPlan& plan, uint64_t b0, size_t nw,
                std::vector<BatchTally>& buffers, Progress& progress) {
  parallel_for(nw, [&](size_t k) {
    BatchTally& t = buffers[k];
    t.clear();
    const auto [first, last] = plan.range(b0 + k);
    uint64_t reported = 0;
    for (uint64_t i = first; i < last; ++i) {
      if (((i - first) & 255) == 0 && interrupted()) break;
      if (!tracer.trace(i, t)) break;  // abandoned inside the walk: the batch stays incomplete
      ++t.photons;
      if (t.photons - reported >= 1024) { progress.add(t.photons - reported); reported = t.photons; }
    }
    progress.add(t.photons - reported);
  });
}

// Why a run ends before its last batch.
enum class Stop { None, Interrupted, TimeLimit, Converged };

// Folds the wave's batches in order into `red` (and their photons into
// `photons`), up to the first one cut short.
Stop fold_wave(const std::vector<BatchTally>& buffers, size_t nw, const BatchPlan& plan, uint64_t b0,
               double rel_error, BatchReduction& red, uint64_t& photons) {
  for (size_t k = 0; k < nw; ++k) {
    const BatchTally& t = buffers[k];
    const auto [first, last] = plan.range(b0 + k);
    // Only whole batches, in order: one cut short (signal, or the deadline inside a walk) ends the run.
    if (t.photons != last - first) return interrupted() ? Stop::Interrupted : Stop::TimeLimit;
    photons += t.photons;
    red.add(t);
    // Checked at fixed batch counts, so the stop does not depend on the wave size.
    if (rel_error > 0 && red.batches() >= 16 && red.batches() % 8 == 0 && red.median_rel_se_psi() <= rel_error)
      return Stop::Converged;
  }
  return Stop::None;
}

// Every batch of the plan, wave by wave, until the last one or a stop;
// between waves it polls the interrupt flag and the time limit.
Stop run_batches(const PhotonTracer& tracer, const BatchPlan& plan, const PhotonCountSettings& s, double t_start,
                 BatchReduction& red, uint64_t& photons) {
  const size_t wave = wave_size(tracer.grid());
  std::vector<BatchTally> buffers(wave, BatchTally(tracer.grid().nz, tracer.grid().nr, s.cosine_at.size()));
  Progress progress("photon_count", plan.todo(), s.quiet);
  Stop stop = Stop::None;
  for (uint64_t b0 = 0; b0 < plan.batches && stop == Stop::None; b0 += wave) {
    const size_t nw = static_cast<size_t>(std::min<uint64_t>(wave, plan.batches - b0));
    trace_wave(tracer, plan, b0, nw, buffers, progress);
    stop = fold_wave(buffers, nw, plan, b0, s.rel_error, red, photons);
    if (stop == Stop::None && interrupted()) stop = Stop::Interrupted;
    if (stop == Stop::None && s.time_limit > 0 && now_seconds() - t_start >= s.time_limit) stop = Stop::TimeLimit;
  }
  progress.finish();
  return stop;
}

}  // namespace

PhotonCountResult count_photons(const Scene& scene, const PhotonCountSettings& s, const PhotonCountState* resume) {
  validate(scene, s);
  const double t_start = now_seconds();
  std::optional<ThreadLimit> limit;
  if (s.threads > 0) limit.emplace(s.threads);
  const PhotonTracer tracer(scene, s, s.time_limit > 0 ? t_start + s.time_limit : 0.0);
  const BatchPlan plan = plan_batches(s, resume);
  BatchReduction red(tracer.grid(), s.tallies, s.cosine_at.size());
  PhotonCountResult res;
  res.grid = scene.psi;
  res.tallies = s.tallies;
  res.max_collisions = s.max_collisions;
  if (resume) {
    red.load(resume->values);
    res.photons = resume->next_photon;
  }
  const Stop stop = run_batches(tracer, plan, s, t_start, red, res.photons);
  res.interrupted = stop == Stop::Interrupted;
  res.time_limit_reached = stop == Stop::TimeLimit;
  res.batches = red.batches();
  res.state.next_photon = res.photons;
  res.state.batch_photons = plan.per_batch;
  red.save(res.state.values);
  red.fill(res, res.photons);
  res.seconds = now_seconds() - t_start;
  return res;
}

}  // namespace bs::pc
