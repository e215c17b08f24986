#include "diff.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>

#include "core/util/error.h"
#include "core/util/fileio.h"
#include "metrics.h"

namespace bs::cmp {

using nlohmann::json;
namespace fs = std::filesystem;

namespace {

constexpr double kZ95 = 1.959963984540054;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double num(const json& r, const char* k) {
  const auto it = r.find(k);
  return it != r.end() && it->is_number() ? it->get<double>() : kNaN;
}

std::string text(const json& r, const char* k) {
  const auto it = r.find(k);
  return it != r.end() && it->is_string() ? it->get<std::string>() : "";
}

const json& rows_of(const json& table, const char* which) {
  if (!table.is_object() || !table.contains("rows") || !table["rows"].is_array())
    throw InputError(fmt::format("compare diff: {} is not a compare results table (no \"rows\" array)", which));
  for (const auto& r : table["rows"])
    if (!r.is_object() || !r.contains("kind") || !r.contains("method") || !r.contains("budget") || !r["kind"].is_string() ||
        !r["method"].is_string())
      throw InputError(fmt::format("compare diff: {} has a row without kind, method and budget", which));
  return table["rows"];
}

std::string row_key(const json& r) {
  const json params = r.contains("params") && r["params"].is_object() ? r["params"] : json::object();
  return fmt::format("{} {} {}={} {}", r["kind"].get<std::string>(), r["method"].get<std::string>(), text(r, "budget_unit"),
                     r["budget"].dump(), params.dump());
}

}  // namespace

DiffResult diff_results(const json& a, const json& b, const json& sweep_a, const json& sweep_b, const DiffOptions& o) {
  DiffResult d;
  std::map<std::string, const json*> ra, rb;
  for (const auto& r : rows_of(a, "A"))
    if (!ra.emplace(row_key(r), &r).second) throw InputError("compare diff: A has two rows " + row_key(r));
  for (const auto& r : rows_of(b, "B"))
    if (!rb.emplace(row_key(r), &r).second) throw InputError("compare diff: B has two rows " + row_key(r));
  std::vector<std::string> keys;
  for (const auto& [k, r] : ra) keys.push_back(k);
  for (const auto& [k, r] : rb)
    if (!ra.count(k)) keys.push_back(k);
  std::sort(keys.begin(), keys.end());

  for (const auto& k : keys) {
    DiffRow row;
    row.key = k;
    const auto ia = ra.find(k), ib = rb.find(k);
    row.in_a = ia != ra.end();
    row.in_b = ib != rb.end();
    const json& any = row.in_a ? *ia->second : *ib->second;
    row.kind = any["kind"].get<std::string>();
    row.method = any["method"].get<std::string>();
    row.params = any.contains("params") ? any["params"] : json::object();
    row.budget = any["budget"];
    if (row.in_a) {
      const json& r = *ia->second;
      row.error_a = num(r, "error"), row.lo_a = num(r, "error_lo"), row.hi_a = num(r, "error_hi");
      row.time_a = num(r, "wall_time_s");
    }
    if (row.in_b) {
      const json& r = *ib->second;
      row.error_b = num(r, "error"), row.lo_b = num(r, "error_lo"), row.hi_b = num(r, "error_hi");
      row.time_b = num(r, "wall_time_s");
    }
    if (row.in_a && row.in_b) {
      row.same_reference = text(*ia->second, "reference") == text(*ib->second, "reference");
      row.decided = std::isfinite(row.error_a) && std::isfinite(row.error_b) && std::isfinite(row.lo_a) &&
                    std::isfinite(row.hi_a) && std::isfinite(row.lo_b) && std::isfinite(row.hi_b);
      row.change = row.error_b - row.error_a;
      if (row.decided) ++d.compared;
    }
    d.rows.push_back(std::move(row));
  }

  d.alpha = o.alpha;
  d.z_threshold = sidak_z(o.alpha, std::max<size_t>(d.compared, 1));
  for (auto& r : d.rows) {
    if (!r.decided) continue;
    const double se_a = (r.hi_a - r.lo_a) / (2 * kZ95), se_b = (r.hi_b - r.lo_b) / (2 * kZ95);
    const double se = std::hypot(se_a, se_b);
    r.z = se > 0 ? r.change / se : (r.change == 0 ? 0.0 : std::copysign(std::numeric_limits<double>::infinity(), r.change));
    r.significant = std::abs(r.z) > d.z_threshold;
    r.exceeds_noise = std::abs(r.change) > 0.5 * (r.hi_a - r.lo_a) && std::abs(r.change) > 0.5 * (r.hi_b - r.lo_b);
    if (r.significant) ++(r.change > 0 ? d.worse : d.better);
  }

  size_t only_a = 0, only_b = 0, undecided = 0, other_ref = 0;
  for (const auto& r : d.rows) {
    only_a += r.in_a && !r.in_b;
    only_b += r.in_b && !r.in_a;
    undecided += r.in_a && r.in_b && !r.decided;
    other_ref += r.in_a && r.in_b && !r.same_reference;
  }
  if (only_a) d.notes.push_back(fmt::format("{} row(s) only in A", only_a));
  if (only_b) d.notes.push_back(fmt::format("{} row(s) only in B", only_b));
  if (undecided) d.notes.push_back(fmt::format("{} row(s) with an error or interval missing in A or B: not compared", undecided));
  if (other_ref)
    d.notes.push_back(fmt::format("{} row(s) scored against a different reference in A and B (each error is against its "
                                  "own run's reference, noise taken out)",
                                  other_ref));
  if (sweep_a.is_object() && sweep_b.is_object()) {
    const auto strip = [](json s) {
      s.erase("methods");  // the methods may differ (that is the point); the rest should not
      s.erase("description");
      return s;
    };
    if (strip(sweep_a) != strip(sweep_b))
      d.notes.push_back("the two sweeps differ outside their methods (sweep.json): rows match by swept values only");
  }
  return d;
}

DiffResult diff_folders(const std::string& out_a, const std::string& out_b, const DiffOptions& o) {
  const auto load = [](const std::string& dir, const char* file, bool required) -> json {
    const fs::path p = fs::path(dir) / file;
    std::error_code ec;
    if (!required && !fs::exists(fs::symlink_status(p, ec))) return nullptr;
    const std::string s = read_text_file(p.string());
    json j = json::parse(s, nullptr, false);
    if (j.is_discarded()) throw InputError(fmt::format("compare diff: {} is not JSON", p.string()));
    return j;
  };
  return diff_results(load(out_a, "results.json", true), load(out_b, "results.json", true),
                      load(out_a, "sweep.json", false), load(out_b, "sweep.json", false), o);
}

json diff_json(const DiffResult& d, const std::string& a, const std::string& b) {
  const auto n = [](double v) { return std::isfinite(v) ? json(v) : json(nullptr); };
  json rows = json::array();
  for (const auto& r : d.rows)
    rows.push_back({{"kind", r.kind},
                    {"method", r.method},
                    {"budget", r.budget},
                    {"params", r.params},
                    {"in_a", r.in_a},
                    {"in_b", r.in_b},
                    {"error_a", r.in_a ? n(r.error_a) : json(nullptr)},
                    {"error_a_lo", r.in_a ? n(r.lo_a) : json(nullptr)},
                    {"error_a_hi", r.in_a ? n(r.hi_a) : json(nullptr)},
                    {"error_b", r.in_b ? n(r.error_b) : json(nullptr)},
                    {"error_b_lo", r.in_b ? n(r.lo_b) : json(nullptr)},
                    {"error_b_hi", r.in_b ? n(r.hi_b) : json(nullptr)},
                    {"change", r.decided ? n(r.change) : json(nullptr)},
                    {"z", r.decided ? n(r.z) : json(nullptr)},
                    {"significant", r.significant},
                    {"exceeds_noise", r.exceeds_noise},
                    {"same_reference", r.same_reference},
                    {"wall_time_a", r.in_a ? n(r.time_a) : json(nullptr)},
                    {"wall_time_b", r.in_b ? n(r.time_b) : json(nullptr)}});
  return {{"format", "beamshaft-compare-diff/1"},
          {"a", a},
          {"b", b},
          {"compared", d.compared},
          {"alpha", d.alpha},
          {"z_threshold", d.z_threshold},
          {"worse", d.worse},
          {"better", d.better},
          {"notes", d.notes},
          {"rows", rows}};
}

std::string diff_text(const DiffResult& d, const std::string& a, const std::string& b) {
  std::string s = fmt::format("compare diff: A = {}, B = {}\n", a, b);
  s += fmt::format("{:<6} {:<13} {:>8} {:<28} {:>22} {:>22} {:>8} {:>7} {:>9}  {}\n", "kind", "method", "budget", "params",
                   "error A [95%]", "error B [95%]", "change", "z", "time B/A", "verdict");
  const auto iv = [](bool in, double e, double lo, double hi) {
    if (!in) return std::string("-");
    if (!std::isfinite(e)) return std::string("n/a");
    return fmt::format("{:.3f} [{:.3f}, {}]", e, lo, std::isfinite(hi) ? fmt::format("{:.3f}", hi) : "inf");
  };
  for (const auto& r : d.rows) {
    std::string verdict = !(r.in_a && r.in_b) ? (r.in_a ? "only in A" : "only in B")
                          : !r.decided        ? "undecided"
                          : r.significant     ? (r.change > 0 ? "WORSE" : "better")
                                              : "same within noise";
    if (r.decided && r.exceeds_noise && !r.significant) verdict += " (beyond each interval)";
    if (!r.same_reference) verdict += "; other reference";
    const std::string ratio = r.in_a && r.in_b && std::isfinite(r.time_a) && std::isfinite(r.time_b) && r.time_a > 0
                                  ? fmt::format("{:.3g}x", r.time_b / r.time_a)
                                  : "-";
    std::string params = r.params.dump();
    if (params.size() > 28) params = params.substr(0, 25) + "...";
    s += fmt::format("{:<6} {:<13} {:>8} {:<28} {:>22} {:>22} {:>8} {:>7} {:>9}  {}\n", r.kind, r.method, r.budget.dump(),
                     params, iv(r.in_a, r.error_a, r.lo_a, r.hi_a), iv(r.in_b, r.error_b, r.lo_b, r.hi_b),
                     r.decided ? fmt::format("{:+.3f}", r.change) : "-", r.decided ? fmt::format("{:.2f}", r.z) : "-",
                     ratio, verdict);
  }
  s += fmt::format("{} rows compared; {} significantly worse, {} significantly better (|z| > {:.2f}: family-wise {:g}% over "
                   "the compared rows)\n",
                   d.compared, d.worse, d.better, d.z_threshold, 100 * d.alpha);
  for (const auto& n : d.notes) s += "note: " + n + "\n";
  return s;
}

}  // namespace bs::cmp
