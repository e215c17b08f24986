#include "collect.h"

#include <fmt/format.h>

#include <cmath>
#include <algorithm>
#include <filesystem>
#include <map>
#include <optional>
#include <set>

#include "core/util/error.h"
#include "core/util/fileio.h"
#include "metrics.h"
#include "methods.h"
#include "reference_chunks.h"

namespace bs::cmp {

using nlohmann::json;
namespace fs = std::filesystem;

const std::vector<std::string>& result_columns() {
  static const std::vector<std::string> c = {
      "config_id",   "params",       "kind",          "method",     "budget",         "budget_unit",
      "rel_rms",     "max_rel",      "p95_rel",       "noise_floor", "above_noise",   "region",
      "wall_time_s", "preprocess_s", "reference",     "reference_time_s", "output",   "reference_output",
      "seed",        "method_noise", "rel_rms_se",    "elements",   "samples_done", "rel_bias",
      "rel_bias_se", "error",        "error_lo",      "error_hi",   "resolved",       "timing_repeats",
      "timing",      "rel_mse",      "rel_mse_bias",  "flip"};
  return c;
}

namespace {

std::string output_name(const Row& r) { return fmt::format("{}_{}_{}.exr", to_string(r.kind), r.method, r.budget); }

// Places the cache file at dst: a hard link when the file system allows (no
// copy of large references), else a copy; atomically either way.
void place(const std::string& src, const std::string& dst) {
  std::error_code ec;
  if (fs::exists(dst, ec) && fs::equivalent(src, dst, ec)) return;
  atomic_write(dst, [&](const std::string& tmp) {
    std::error_code e2;
    fs::remove(tmp, e2);
    fs::create_hard_link(src, tmp, e2);
    if (e2) fs::copy_file(src, tmp, fs::copy_options::overwrite_existing);
  });
}

}  // namespace

std::optional<CachedResult> load_reference(const Plan& plan, const Cache& cache, const std::vector<std::string>& keys,
                                           std::string* missing) {
  std::vector<CachedResult> parts;
  for (const auto& k : keys) {
    auto r = cache.load(plan.job(k));
    if (!r) {
      if (missing) *missing = k;
      return std::nullopt;
    }
    parts.push_back(std::move(*r));
  }
  if (parts.size() == 1) return std::move(parts.front());
  CachedResult m;
  std::vector<ChunkInput> in;
  for (size_t i = 0; i < parts.size(); ++i) {
    const CachedResult& c = parts[i];
    in.push_back({&c.out, c.samples_done ? c.samples_done : plan.job(keys[i]).budget, keys[i]});
    m.run_seconds += c.run_seconds;
    m.preprocess_seconds += c.preprocess_seconds;
    m.samples_done += in.back().samples;
  }
  m.out = merge_chunks(in);
  m.timing = fmt::format("sum of {} chunk runs", parts.size());
  return m;
}

json result_row(const Plan& plan, const Row& row, const CachedResult& x, const CachedResult& ref) {
  const std::string ch = value_channel(row.kind);
  const Image& xo = x.out;
  const Image& ro = ref.out;
  if (xo.width != ro.width || xo.height != ro.height)
    throw std::runtime_error(fmt::format("{}: {} output is {}x{}, its reference {}x{}", row.config_id, row.method,
                                         xo.width, xo.height, ro.width, ro.height));
  const Region region = make_region(row.kind, ro.width, ro.height, plan.metrics, psi_dr_of(ro));
  const auto* xv = xo.channel_index(ch + ".var") >= 0 ? &xo.channel(ch + ".var") : nullptr;
  const auto* rv = ro.channel_index(ch + ".var") >= 0 ? &ro.channel(ch + ".var") : nullptr;
  Metrics m = compute_metrics(xo.channel(ch), xv, ro.channel(ch), rv, region, plan.metrics,
                              {variance_dof_of(xo), variance_dof_of(ro)});
  if (row.kind == OutputKind::Image) m.flip = image_flip(xo.channel(ch), ro.channel(ch), ro.width, ro.height);
  const std::string dir = "configs/" + row.config_id + "/";
  json r = row_columns_json(row);
  r.update({{"region", region.description},
            {"wall_time_s", x.run_seconds},
            {"preprocess_s", x.preprocess_seconds},
            {"reference_time_s", ref.run_seconds + ref.preprocess_seconds},
            {"output", dir + output_name(row)},
            {"reference_output", dir + to_string(row.kind) + "_reference.exr"},
            {"seed", row.seed ? json(row.seed) : json(nullptr)},
            {"samples_done", x.samples_done},
            {"timing_repeats", x.timing_repeats},
            {"timing", x.timing}});
  r.update(metrics_json(m, xv != nullptr));
  return r;
}

std::string results_csv(const json& table) {
  std::vector<std::string> params;
  for (const auto& r : table.at("rows"))
    for (auto it = r.at("params").begin(); it != r.at("params").end(); ++it)
      if (std::find(params.begin(), params.end(), it.key()) == params.end()) params.push_back(it.key());
  auto cell = [](const json& v) -> std::string {
    if (v.is_null()) return "";
    if (v.is_boolean()) return v.get<bool>() ? "true" : "false";
    if (v.is_number_float()) return fmt::format("{:.9g}", v.get<double>());
    std::string s = v.is_string() ? v.get<std::string>() : v.dump();
    if (s.find_first_of(",\"\n") == std::string::npos) return s;
    std::string q = "\"";
    for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
    return q + "\"";
  };
  std::string out;
  std::vector<std::string> header;
  for (const auto& c : table.at("columns")) {
    if (c == "params") {
      for (const auto& p : params) header.push_back(fmt::format("param:{}", p));
    } else {
      header.push_back(c.get<std::string>());
    }
  }
  for (size_t i = 0; i < header.size(); ++i) {
    if (i) out += ',';
    out += cell(header[i]);
  }
  out += "\n";
  for (const auto& r : table.at("rows")) {
    std::vector<std::string> cells;
    for (const auto& c : table.at("columns")) {
      if (c == "params") {
        for (const auto& p : params) cells.push_back(r.at("params").contains(p) ? cell(r.at("params").at(p)) : "");
      } else {
        cells.push_back(cell(r.at(c.get<std::string>())));
      }
    }
    for (size_t i = 0; i < cells.size(); ++i) {
      if (i) out += ',';
      out += cells[i];
    }
    out += "\n";
  }
  return out;
}

CollectReport collect(const Plan& plan, const Cache& cache, const std::string& out_dir, const json& provenance,
                      bool partial) {
  CollectReport rep;
  fs::create_directories(out_dir);
  json table = {{"columns", result_columns()}, {"rows", json::array()}};
  std::map<std::string, std::optional<CachedResult>> loaded;
  auto get = [&](const std::string& key) -> const std::optional<CachedResult>& {
    auto it = loaded.find(key);
    if (it == loaded.end()) it = loaded.emplace(key, cache.load(plan.job(key))).first;
    return it->second;
  };
  // The folder shows one sweep: configuration folders of another (an earlier
  // sweep into the same --out) are removed, never mixed into this one's.
  std::error_code ec;
  std::set<std::string> ids;
  for (const auto& c : plan.configs) ids.insert(c.id);
  for (const auto& e : fs::directory_iterator(fs::path(out_dir) / "configs", ec)) {
    const std::string name = e.path().filename().string();
    if (is_config_id(name) && !ids.count(name) && fs::is_directory(fs::symlink_status(e.path(), ec)))
      rep.removed_configs += fs::remove_all(e.path(), ec) > 0;
  }
  for (const auto& c : plan.configs) {
    fs::create_directories(fs::path(out_dir) / "configs" / c.id);
    atomic_write_text((fs::path(out_dir) / "configs" / c.id / "scene.json").string(), c.scene.dump(2) + "\n");
  }
  // References by their chunk list (a merge is made once per configuration
  // and kind), written to the output folder: a hard link to a one-run
  // reference's cache file, a new file for a merge.
  std::map<std::vector<std::string>, std::optional<CachedResult>> refs;
  std::map<std::vector<std::string>, std::string> ref_missing;
  auto get_ref = [&](const std::vector<std::string>& keys) -> const std::optional<CachedResult>& {
    auto it = refs.find(keys);
    if (it == refs.end()) it = refs.emplace(keys, load_reference(plan, cache, keys, &ref_missing[keys])).first;
    return it->second;
  };
  auto write_ref = [&](const std::vector<std::string>& keys, const std::string& config_id, OutputKind kind) {
    const std::string dst = (fs::path(out_dir) / "configs" / config_id / (std::string(to_string(kind)) + "_reference.exr")).string();
    if (keys.size() == 1) place(cache.path(keys.front()), dst);
    else write_exr(dst, get_ref(keys)->out);
  };
  for (const auto& pr : plan.references) {
    if (!get_ref(pr.keys)) {
      if (!partial && plan.rows.empty())
        throw InputError(fmt::format("reference '{}' for {} is not in the cache {}: run the sweep first", pr.label,
                                     pr.config_id, cache.dir()));
      continue;
    }
    write_ref(pr.keys, pr.config_id, pr.kind);
    ++rep.references;
  }
  for (const Row& row : plan.rows) {
    const auto& x = get(row.job_key);
    const std::vector<std::string> ref_keys = row.reference_keys();
    const auto& ref = get_ref(ref_keys);
    if (!x || !ref) {
      const Job& missing = plan.job(!ref ? ref_missing[ref_keys] : row.job_key);
      if (!partial)
        throw InputError(fmt::format("result of '{}' for {} is not in the cache {}: run the sweep first",
                                     missing.label(), row.config_id, cache.dir()));
      ++rep.missing;
      continue;
    }
    json r = result_row(plan, row, *x, *ref);
    place(cache.path(row.job_key), (fs::path(out_dir) / r.at("output").get<std::string>()).string());
    if (plan.references.empty()) write_ref(ref_keys, row.config_id, row.kind);  // an older plan
    table["rows"].push_back(std::move(r));
    ++rep.rows;
    loaded.erase(row.job_key);  // keep memory bounded: references are shared, method outputs are not
  }
  json sweep = plan.sweep;
  atomic_write_text((fs::path(out_dir) / "sweep.json").string(), sweep.dump(2) + "\n");
  atomic_write_text((fs::path(out_dir) / "provenance.json").string(), provenance.dump(2) + "\n");
  rep.results_json = (fs::path(out_dir) / "results.json").string();
  rep.results_csv = (fs::path(out_dir) / "results.csv").string();
  atomic_write_text(rep.results_json, table.dump(2) + "\n");
  atomic_write_text(rep.results_csv, results_csv(table));
  rep.table = std::move(table);
  return rep;
}

}  // namespace bs::cmp
