#include "photon_count.h"

#include <fmt/format.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <optional>

#include "batch_tally.h"
#include "core/error.h"
#include "core/interrupt.h"
#include "core/parallel.h"
#include "core/progress.h"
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

// Median relative se of psi over the inner bins (j < ceil(nr/2), mean > 0); +inf if none.
double median_rel_se(const BatchMoments& psi, int nz, int nr) {
  std::vector<double> rel;
  const int inner = (nr + 1) / 2;
  for (int i = 0; i < nz; ++i)
    for (int j = 0; j < inner; ++j) {
      const size_t b = static_cast<size_t>(i) * nr + j;
      if (psi.mean(b) > 0) rel.push_back(psi.se(b) / psi.mean(b));
    }
  if (rel.empty()) return kInf;
  const size_t k = rel.size() / 2;
  std::nth_element(rel.begin(), rel.begin() + static_cast<long>(k), rel.end());
  return rel[k];
}

}  // namespace

PhotonCountResult count_photons(const Scene& scene, const PhotonCountSettings& s, const PhotonCountState* resume) {
  validate(scene, s);
  const double t_start = now_seconds();
  std::optional<ThreadLimit> limit;
  if (s.threads > 0) limit.emplace(s.threads);
  const PhotonTracer tracer(scene, s, s.time_limit > 0 ? t_start + s.time_limit : 0.0);
  const CylGrid& g = tracer.grid();
  const size_t bins = static_cast<size_t>(g.nz) * g.nr, planes = static_cast<size_t>(g.nz) + 1;
  uint64_t per_batch = batch_size(s);
  if (resume) {
    if (s.batch_photons > 0 && s.batch_photons != resume->batch_photons)
      throw InputError(fmt::format("resume: the file used batches of {} photons, this run asks for {}",
                                   resume->batch_photons, s.batch_photons));
    if (resume->batch_photons < 1) throw InputError("resume: the file's batch size is 0");
    per_batch = resume->batch_photons;
  }
  const uint64_t start = resume ? resume->next_photon : 0;
  const uint64_t todo = s.photons > start ? s.photons - start : 0;
  const uint64_t n_batches = (todo + per_batch - 1) / per_batch;
  const size_t n_cos = s.cosine_at.size();

  // Reducers, fed batch by batch in index order; those of a tally left out
  // are empty (their state is 2 values, so the state's size depends on the tallies).
  const Tallies& want = s.tallies;
  const size_t n_fl = want.orders || want.direct ? kOrders * bins : 0, n_psi = want.psi ? bins : 0;
  const size_t n_pl = want.moments ? planes : 0;
  BatchMoments fluence(n_fl), psi(n_psi);
  BatchMoments planes_scat(n_pl, true);  // x = M2, y = M0 of orders >= 1
  BatchMoments planes_in(n_pl, true);    // the same for crossings at r < r_max
  BatchMoments m0_order(kOrders * n_pl), m2_order(kOrders * n_pl);
  BatchMoments totals(kNumTotals), cosine(n_cos, true);
  double total_sums[kNumTotals] = {}, total_comp[kNumTotals] = {};

  const int concurrency = std::max(1, tbb::this_task_arena::max_concurrency());
  const double buffer_bytes = 8.0 * kOrders * (static_cast<double>(bins) + 2.0 * planes);
  const size_t wave = static_cast<size_t>(std::clamp(1e9 / buffer_bytes, 1.0, 2.0 * concurrency));
  std::vector<BatchTally> buffers(wave, BatchTally(g.nz, g.nr, n_cos));
  std::vector<double> psi_sum(bins), m2_scat(planes), m0_scat(planes);
  // The reducers in the order of PhotonCountState::values.
  BatchMoments* reducers[] = {&fluence, &psi, &planes_scat, &planes_in, &m0_order, &m2_order, &totals, &cosine};
  PhotonCountResult res;
  res.grid = scene.psi;
  res.tallies = want;
  res.max_collisions = s.max_collisions;
  if (resume) {
    size_t need = 2 * kNumTotals;
    for (const BatchMoments* m : reducers) need += m->state_size();
    if (resume->values.size() != need)
      throw InputError(fmt::format("resume: the file's state has {} values, this scene and settings need {}",
                                   resume->values.size(), need));
    const double* in = resume->values.data();
    for (BatchMoments* m : reducers) in += m->load(in, m->state_size());
    std::copy(in, in + kNumTotals, total_sums);
    std::copy(in + kNumTotals, in + 2 * kNumTotals, total_comp);
    res.photons = resume->next_photon;
  }
  Progress progress("photon_count", todo, s.quiet);
  bool stop = false;

  for (uint64_t b0 = 0; b0 < n_batches && !stop; b0 += wave) {
    const size_t nw = static_cast<size_t>(std::min<uint64_t>(wave, n_batches - b0));
    auto batch_range = [&](size_t k) {
      const uint64_t first = start + (b0 + k) * per_batch;
      return std::pair<uint64_t, uint64_t>(first, std::min(s.photons, first + per_batch));
    };
    parallel_for(nw, [&](size_t k) {
      BatchTally& t = buffers[k];
      t.clear();
      const auto [first, last] = batch_range(k);
      uint64_t reported = 0;
      for (uint64_t i = first; i < last; ++i) {
        if (((i - first) & 255) == 0 && interrupted()) break;
        if (!tracer.trace(i, t)) break;  // abandoned inside the walk: the batch stays incomplete
        ++t.photons;
        if (t.photons - reported >= 1024) { progress.add(t.photons - reported); reported = t.photons; }
      }
      progress.add(t.photons - reported);
    });
    for (size_t k = 0; k < nw && !stop; ++k) {
      const BatchTally& t = buffers[k];
      const auto [first, last] = batch_range(k);
      // Only whole batches, in order: one cut short (signal, or the deadline inside a walk) ends the run.
      if (t.photons != last - first) {
        if (interrupted()) res.interrupted = true;
        else res.time_limit_reached = true;
        stop = true;
        break;
      }
      const double n = static_cast<double>(t.photons);
      res.photons += t.photons;
      fluence.add(t.fluence.data(), nullptr, n);  // (a no-op when empty)
      if (want.psi) {
        for (size_t b = 0; b < bins; ++b) psi_sum[b] = t.fluence[bins + b] + t.fluence[2 * bins + b] +
                                                     t.fluence[3 * bins + b] + t.fluence[4 * bins + b];
        psi.add(psi_sum.data(), nullptr, n);
      }
      if (want.moments) {
        for (size_t i = 0; i < planes; ++i) {
          m0_scat[i] = m2_scat[i] = 0;
          for (int o = 1; o < kOrders; ++o) {
            m0_scat[i] += t.m0[o * planes + i];
            m2_scat[i] += t.m2[o * planes + i];
          }
        }
        planes_scat.add(m2_scat.data(), m0_scat.data(), n);
        planes_in.add(t.m2_in.data(), t.m0_in.data(), n);
        m0_order.add(t.m0.data(), nullptr, n);
        m2_order.add(t.m2.data(), nullptr, n);
      }
      double batch_totals[kNumTotals];
      for (int q = 0; q < kNumTotals; ++q) batch_totals[q] = t.total(q);
      totals.add(batch_totals, nullptr, n);
      for (int q = 0; q < kNumTotals; ++q) {  // Neumaier, as within the batches
        const double a = total_sums[q], b = batch_totals[q], c = a + b;
        total_comp[q] += std::abs(a) >= std::abs(b) ? (a - c) + b : (b - c) + a;
        total_sums[q] = c;
      }
      cosine.add(t.cos_wc.data(), t.cos_w.data(), n);
      // Checked at fixed batch counts, so the stop does not depend on the wave size.
      if (s.rel_error > 0 && psi.batches() >= 16 && psi.batches() % 8 == 0 &&
          median_rel_se(psi, g.nz, g.nr) <= s.rel_error)
        stop = true;
    }
    if (!stop && interrupted()) res.interrupted = stop = true;
    if (!stop && s.time_limit > 0 && now_seconds() - t_start >= s.time_limit) res.time_limit_reached = stop = true;
  }
  progress.finish();
  res.batches = totals.batches();  // every reducer sees the same batches
  res.state.next_photon = res.photons;
  res.state.batch_photons = per_batch;
  for (const BatchMoments* m : reducers) m->save(res.state.values);
  res.state.values.insert(res.state.values.end(), total_sums, total_sums + kNumTotals);
  res.state.values.insert(res.state.values.end(), total_comp, total_comp + kNumTotals);

  // Per photon, per unit volume for the fluence.
  auto fill = [](Tally& out, const BatchMoments& m, size_t offset, size_t n, auto scale) {
    out.mean.resize(n);
    out.se.resize(n);
    for (size_t i = 0; i < n; ++i) {
      out.mean[i] = m.mean(offset + i) * scale(i);
      out.se[i] = m.se(offset + i) * scale(i);
    }
  };
  auto per_volume = [&](size_t b) { return 1.0 / g.volume(static_cast<int>(b % g.nr)); };
  auto one = [](size_t) { return 1.0; };
  for (int o = 0; o < kOrders; ++o) {
    if (o == 0 ? want.direct : want.orders) fill(res.order[o], fluence, o * bins, bins, per_volume);
    if (want.moments) {
      fill(res.M0_order[o], m0_order, o * planes, planes, one);
      fill(res.M2_order[o], m2_order, o * planes, planes, one);
    }
  }
  if (want.psi) fill(res.psi, psi, 0, bins, per_volume);
  if (want.moments) {
    fill(res.M2, planes_scat, 0, planes, one);
    fill(res.M2_in, planes_in, 0, planes, one);
  }
  auto fill_pair = [&](Tally& m0, Tally& r2, const BatchMoments& m) {
    for (Tally* t : {&m0, &r2}) t->mean.resize(planes), t->se.resize(planes);
    for (size_t i = 0; i < planes; ++i) {
      m0.mean[i] = m.mean_y(i);
      m0.se[i] = m.se_y(i);
      r2.mean[i] = m.ratio(i);
      r2.se[i] = m.ratio_se(i);
    }
  };
  if (want.moments) {
    fill_pair(res.M0, res.r2, planes_scat);
    fill_pair(res.M0_in, res.r2_in, planes_in);
  }
  res.totals_mean.resize(kNumTotals);
  res.totals_se.resize(kNumTotals);
  for (int q = 0; q < kNumTotals; ++q) {
    // Plain sums / N keep the energy balance exact to rounding.
    res.totals_mean[q] = res.photons ? (total_sums[q] + total_comp[q]) / static_cast<double>(res.photons) : 0.0;
    res.totals_se[q] = totals.se(q);
  }
  res.mean_cosine.mean.resize(n_cos);
  res.mean_cosine.se.resize(n_cos);
  for (size_t k = 0; k < n_cos; ++k) {
    res.mean_cosine.mean[k] = cosine.ratio(k);
    res.mean_cosine.se[k] = cosine.ratio_se(k);
  }
  res.seconds = now_seconds() - t_start;
  return res;
}

}  // namespace bs::pc
