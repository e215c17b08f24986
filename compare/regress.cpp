#include "regress.h"

#include <fmt/format.h>

#include <beamshaft/version.h>
#include <cmath>
#include <ctime>
#include <filesystem>

#include "core/util/progress.h"
#include "metrics.h"
#include "core/util/error.h"
#include "core/util/fileio.h"
#include "core/util/interrupt.h"

namespace bs::cmp {

using nlohmann::json;
namespace fs = std::filesystem;

namespace {


std::string config_label(const std::string& id) { return id.substr(0, id.find('-')); }

std::string row_id(const json& r) {
  return fmt::format("{} {} {} {}={}", config_label(r.at("config_id").get<std::string>()), r.at("kind").get<std::string>(),
                     r.at("method").get<std::string>(), r.at("budget_unit").get<std::string>(), r.at("budget").dump());
}

double val(const json& v) { return v.is_number() ? v.get<double>() : std::nan(""); }

}  // namespace

DriftTest drift_test(const Image& now, const Image& base, OutputKind kind) {
  const std::string ch = value_channel(kind);
  DriftTest t;
  if (now.width != base.width || now.height != base.height) {
    t.pass = false;
    t.worst_z = INFINITY;
    return t;
  }
  const auto& a = now.channel(ch);
  const auto& b = base.channel(ch);
  const bool av = now.channel_index(ch + ".var") >= 0, bv = base.channel_index(ch + ".var") >= 0;
  double sa = 0, sb = 0, var_sum = 0, se_sum = 0;
  std::vector<double> z;
  for (size_t i = 0; i < a.size(); ++i) {
    const double va = av ? std::max(0.0f, now.channel(ch + ".var")[i]) : 0.0;
    const double vb = bv ? std::max(0.0f, base.channel(ch + ".var")[i]) : 0.0;
    sa += a[i];
    sb += b[i];
    var_sum += va + vb;
    se_sum += std::sqrt(va) + std::sqrt(vb);
    if (va + vb > 0) z.push_back(std::abs(a[i] - b[i]) / std::sqrt(va + vb));
    else if (a[i] != b[i]) z.push_back(INFINITY);
  }
  t.tested = z.size();
  t.threshold = sidak_z(1e-3, z.size() + 1);
  for (double v : z) t.worst_z = std::max(t.worst_z, v);
  const double sum_se = kind == OutputKind::Psi ? se_sum : std::sqrt(var_sum);
  t.sum_z = sum_se > 0 ? std::abs(sa - sb) / sum_se : (sa == sb ? 0.0 : INFINITY);
  t.pass = !(t.worst_z > t.threshold) && !(t.sum_z > t.threshold);
  return t;
}

std::vector<Finding> compare_with_baseline(const json& baseline, const std::string& baseline_dir, const json& table,
                                           const std::string& out_dir) {
  std::vector<Finding> f;
  std::map<std::string, json> now;
  for (const auto& r : table.at("rows")) now[row_id(r)] = r;
  size_t ok = 0;
  for (const auto& b : baseline.at("rows")) {
    const std::string id = fmt::format("{} {} {} {}={}", b.at("config").get<std::string>(), b.at("kind").get<std::string>(),
                                       b.at("method").get<std::string>(), b.at("budget_unit").get<std::string>(),
                                       b.at("budget").dump());
    const auto it = now.find(id);
    if (it == now.end()) {
      f.push_back({true, fmt::format("{}: in the baseline but not produced any more", id)});
      continue;
    }
    const json& r = it->second;
    if (r.at("params") != b.at("params")) {
      f.push_back({true, fmt::format("{}: configuration changed ({} -> {})", id, b.at("params").dump(), r.at("params").dump())});
      continue;
    }
    const double e = val(r.at("rel_rms")), e0 = val(b.at("rel_rms"));
    const double se = val(r.at("rel_rms_se")), se0 = val(b.at("rel_rms_se"));
    const double tol = 4 * std::hypot(std::isfinite(se) ? se : 0.0, std::isfinite(se0) ? se0 : 0.0) + 1e-6;
    if (!std::isfinite(e)) {
      f.push_back({true, fmt::format("{}: rel_rms is not finite (baseline {:.4g})", id, e0)});
    } else if (e > e0 + tol) {
      f.push_back({true, fmt::format("{}: rel_rms grew {:.4g} -> {:.4g}, beyond the noise allowance {:.2g}", id, e0, e, tol)});
    } else if (e < e0 - tol) {
      f.push_back({false, fmt::format("{}: rel_rms improved {:.4g} -> {:.4g} (record it with --update)", id, e0, e)});
    } else {
      ++ok;
    }
    now.erase(it);
  }
  for (const auto& [id, r] : now) f.push_back({false, fmt::format("{}: new row, not in the baseline (record it with --update)", id)});
  for (const auto& b : baseline.at("references")) {
    const std::string label = fmt::format("reference {} {}", b.at("config").get<std::string>(), b.at("kind").get<std::string>());
    const json* match = nullptr;
    for (const auto& r : table.at("rows"))
      if (config_label(r.at("config_id").get<std::string>()) == b.at("config") && r.at("kind") == b.at("kind")) match = &r;
    if (!match) {
      f.push_back({true, label + ": in the baseline but not produced any more"});
      continue;
    }
    if (match->at("reference") != b.at("reference")) {
      f.push_back({true, fmt::format("{}: reference changed ({} -> {})", label, b.at("reference").get<std::string>(),
                                     match->at("reference").get<std::string>())});
      continue;
    }
    const Image base = read_exr((fs::path(baseline_dir) / b.at("file").get<std::string>()).string());
    const Image cur = read_exr((fs::path(out_dir) / match->at("reference_output").get<std::string>()).string());
    const DriftTest t = drift_test(cur, base, b.at("kind").get<OutputKind>());
    if (!t.pass)
      f.push_back({true, fmt::format("{}: ground truth drifted: worst |z| {:.2f}, |z| of the sum {:.2f}, threshold {:.2f} "
                                     "over {} elements", label, t.worst_z, t.sum_z, t.threshold, t.tested)});
    else ++ok;
  }
  f.push_back({false, fmt::format("{} rows and references within their noise allowance", ok)});
  return f;
}

std::vector<std::string> write_baseline(const json& old_baseline, const std::string& path, const json& table,
                                        const std::string& out_dir, const std::string& sweep_file) {
  const fs::path dir = fs::path(path).parent_path();
  const std::string sub = fs::path(path).stem().string();
  fs::create_directories(dir / sub);
  json b = {{"format", "beamshaft-regress/1"}, {"sweep", sweep_file}, {"code_version", kCodeVersion},
            {"updated", bs::utc_now()}, {"rows", json::array()}, {"references", json::array()}};
  std::map<std::string, bool> refs_done;
  for (const auto& r : table.at("rows")) {
    const std::string cfg = config_label(r.at("config_id").get<std::string>());
    b["rows"].push_back({{"config", cfg}, {"params", r.at("params")}, {"kind", r.at("kind")}, {"method", r.at("method")},
                         {"budget", r.at("budget")}, {"budget_unit", r.at("budget_unit")}, {"rel_rms", r.at("rel_rms")},
                         {"noise_floor", r.at("noise_floor")}, {"method_noise", r.at("method_noise")},
                         {"rel_rms_se", r.at("rel_rms_se")}});
    const std::string ref_id = cfg + "_" + r.at("kind").get<std::string>();
    if (refs_done[ref_id]) continue;
    refs_done[ref_id] = true;
    const std::string file = sub + "/" + ref_id + "_reference.exr";
    // Only the scored channel and its variance: baselines live in the repository.
    const Image full = read_exr((fs::path(out_dir) / r.at("reference_output").get<std::string>()).string());
    const std::string ch = value_channel(r.at("kind").get<OutputKind>());
    Image slim(full.width, full.height);
    slim.meta = full.meta;
    // The repository is read on other machines: no folder of this one in it.
    if (const auto jt = slim.meta.find("job"); jt != slim.meta.end()) {
      json jr = json::parse(jt->second, nullptr, false);
      if (jr.is_object()) {
        jr.erase("base_dir");
        jr.erase("configs");
        jt->second = jr.dump();
      }
    }
    slim.meta.erase("content_hash");  // of the full cache file, not of this slim copy
    for (const std::string& c : {ch, ch + ".var"})
      if (full.channel_index(c) >= 0) slim.add_channel(c) = full.channel(c);
    write_exr((dir / file).string(), slim);
    b["references"].push_back({{"config", cfg}, {"params", r.at("params")}, {"kind", r.at("kind")},
                               {"reference", r.at("reference")}, {"file", file}});
  }
  // What changed, for the message and the record.
  std::vector<std::string> changes;
  std::map<std::string, json> old_rows;
  if (old_baseline.contains("rows"))
    for (const auto& r : old_baseline.at("rows"))
      old_rows[fmt::format("{} {} {} {}={}", r.at("config").get<std::string>(), r.at("kind").get<std::string>(),
                           r.at("method").get<std::string>(), r.at("budget_unit").get<std::string>(), r.at("budget").dump())] = r;
  size_t same = 0;
  for (const auto& r : b["rows"]) {
    const std::string id = fmt::format("{} {} {} {}={}", r.at("config").get<std::string>(), r.at("kind").get<std::string>(),
                                       r.at("method").get<std::string>(), r.at("budget_unit").get<std::string>(), r.at("budget").dump());
    const auto it = old_rows.find(id);
    if (it == old_rows.end()) changes.push_back(fmt::format("added {}: rel_rms {:.4g}", id, val(r.at("rel_rms"))));
    else if (it->second.at("rel_rms") != r.at("rel_rms") || it->second.at("params") != r.at("params"))
      changes.push_back(fmt::format("changed {}: rel_rms {:.4g} -> {:.4g}", id, val(it->second.at("rel_rms")), val(r.at("rel_rms"))));
    else ++same;
    if (it != old_rows.end()) old_rows.erase(it);
  }
  for (const auto& [id, r] : old_rows) changes.push_back("removed " + id);
  changes.push_back(fmt::format("{} rows unchanged", same));
  b["changes"] = changes;
  atomic_write_text(path, b.dump(2) + "\n");
  return changes;
}

std::string default_regress_sweep() { return std::string(BS_SOURCE_DIR) + "/scenes/regress.json"; }
std::string default_regress_baselines() { return std::string(BS_SOURCE_DIR) + "/tests/baselines/regress.json"; }

int run_regress(const RegressOptions& opt, const MethodRegistry& reg, const std::string& command) {
  const Sweep sweep = load_sweep(opt.sweep, reg);
  const std::vector<Config> configs = expand(sweep);
  Plan first = make_plan(sweep, configs, reg);  // every configuration valid before any work
  json baseline = json::object();
  const bool have_baseline = fs::is_regular_file(opt.baselines);
  if (have_baseline) {
    baseline = json::parse(read_text_file(opt.baselines), nullptr, false);
    if (baseline.is_discarded() || !baseline.contains("rows") || !baseline.contains("references"))
      throw InputError(fmt::format("{}: not a regress baseline file", opt.baselines));
  } else if (!opt.update) {
    throw InputError(fmt::format("{}: no baselines yet; create them with `compare regress --update`", opt.baselines));
  }
  // Cold: a private cache emptied first, so the suite measures this build.
  const std::string cache_dir = (fs::path(opt.out) / "cache").string();
  fs::remove_all(cache_dir);
  const Cache cache(cache_dir);
  // The cache is empty: the plan without it is the first wave's.
  const SweepRun sr = run_sweep(sweep, configs, std::move(first), reg, cache, opt.exec);
  const Plan& plan = sr.plan;
  const ExecReport& ex = sr.exec;
  if (ex.interrupted) {
    fmt::print(stderr, "compare regress: interrupted\n");
    return 130;
  }
  for (const auto& e : ex.failures) fmt::print(stderr, "compare regress: FAILED job {}\n", e);
  if (ex.failed) return 1;
  const json prov = {{"code_version", kCodeVersion}, {"command", command}, {"started", bs::utc_now()},
                     {"cache_dir", cache_dir}, {"sweep_file", opt.sweep}, {"baselines", opt.baselines}};
  const CollectReport col = collect(plan, cache, opt.out, prov, false);
  if (opt.update) {
    const auto changes = write_baseline(baseline, opt.baselines, col.table, opt.out, "scenes/" + fs::path(opt.sweep).filename().string());
    fmt::print("compare regress --update: baselines rewritten in {}\n", opt.baselines);
    for (const auto& c : changes) fmt::print("  {}\n", c);
    return 0;
  }
  const auto findings = compare_with_baseline(baseline, fs::path(opt.baselines).parent_path().string(), col.table, opt.out);
  size_t failures = 0;
  for (const auto& f : findings) {
    fmt::print("{} {}\n", f.failure ? "FAIL" : "    ", f.text);
    failures += f.failure;
  }
  fmt::print("compare regress: {} ({} failure{}); results in {}\n", failures ? "FAILED" : "passed", failures,
             failures == 1 ? "" : "s", col.results_csv);
  return failures ? 1 : 0;
}

}  // namespace bs::cmp
