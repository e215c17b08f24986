#include "sweep.h"

#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <optional>
#include <set>

#include "core/util/error.h"
#include "core/util/fileio.h"
#include "core/scene/json_fields.h"
#include "external_method.h"
#include "hash.h"
#include "core/util/json_path.h"
#include "plan.h"
#include "reference_chunks.h"
#include "vocabulary.h"

namespace bs::cmp {

using nlohmann::json;
namespace fs = std::filesystem;

namespace {

// Budgets past what the method's own tool accepts are refused here, not
// hours later inside a job.
void check_budget_limit(const Fields& f, const std::string& field, const MethodEntry& e,
                        const std::vector<uint64_t>& budgets) {
  for (uint64_t b : budgets)
    if (e.max_budget && b > e.max_budget)
      f.fail(field, fmt::format("{} {} is more than {} accepts ({} at most)", b, e.budget_unit, e.name, e.max_budget));
}

std::vector<uint64_t> parse_budget_list(const Fields& f, const std::string& key, const json& v) {
  if (!v.is_array() || v.empty()) f.fail(key, "expected a non-empty array of positive integers");
  std::vector<uint64_t> out;
  for (const auto& x : v) {
    if (!x.is_number() || x.get<double>() < 1 || x.get<double>() > 1e15 || x.get<double>() != std::floor(x.get<double>()))
      f.fail(key, fmt::format("budgets must be integers in [1, 1e15], got {}", x.dump()));
    out.push_back(x.get<uint64_t>());
  }
  return out;
}

Axis parse_axis(const Fields& f) {
  Axis a;
  const json& vals = f.array("values");
  if (vals.empty() || vals.size() > 10000) f.fail("values", "needs 1 to 10000 values");
  if (f.has("field")) {
    if (f.has("fields")) f.fail("fields", "give either field or fields, not both");
    a.fields.push_back(f.string("field"));
    for (const auto& v : vals) a.values.push_back({v});
  } else {
    const json& names = f.array("fields");
    if (names.empty()) f.fail("fields", "needs at least one field");
    for (const auto& n : names) {
      if (!n.is_string()) f.fail("fields", "expected field names (strings)");
      a.fields.push_back(n.get<std::string>());
    }
    for (const auto& v : vals) {
      if (!v.is_array() || v.size() != a.fields.size())
        f.fail("values", fmt::format("each value must be an array of {} entries, one per field", a.fields.size()));
      a.values.push_back(std::vector<json>(v.begin(), v.end()));
    }
  }
  for (const auto& n : a.fields)
    if (n.empty() || n.find('=') != std::string::npos) f.fail("field", fmt::format("'{}' is not a field path", n));
  f.finish();
  return a;
}

// The kinds a method entry runs for: its "kinds", else every sweep kind the
// method exists for.
std::vector<OutputKind> parse_method_kinds(const Fields& f, const std::string& method,
                                           const std::vector<OutputKind>& sweep_kinds, const MethodRegistry& reg) {
  std::vector<OutputKind> out;
  if (f.has("kinds")) {
    for (const auto& k : f.array("kinds")) {
      const OutputKind kind = parse_kind(f, "kinds", k);
      reg.get(kind, method);  // throws InputError if absent
      out.push_back(kind);
    }
    return out;
  }
  for (const auto& k : sweep_kinds)
    if (reg.find(k, method)) out.push_back(k);
  if (out.empty()) {
    try {
      reg.get(sweep_kinds.empty() ? OutputKind::Image : sweep_kinds.front(), method);
    } catch (const InputError& e) {
      f.fail("name", e.what());
    }
  }
  return out;
}

// "budgets": one list for every kind, or a list per kind; none = {0}, the
// scene's value (budget_field) or the method's default.
std::vector<uint64_t> parse_method_budgets(const Fields& f, const MethodSpec& m, OutputKind kind,
                                           const MethodRegistry& reg) {
  std::vector<uint64_t> b;
  const std::string k = to_string(kind);
  if (f.has("budgets")) {
    const json& bj = f.raw("budgets");
    if (bj.is_object()) {
      if (bj.contains(k)) b = parse_budget_list(f, "budgets." + k, bj.at(k));
      for (auto it = bj.begin(); it != bj.end(); ++it)
        if (const auto ik = output_kind_from(it.key()); !ik || std::find(m.kinds.begin(), m.kinds.end(), *ik) == m.kinds.end())
          f.fail("budgets", fmt::format("'{}' is not a kind this method runs for", it.key()));
    } else {
      b = parse_budget_list(f, "budgets", bj);
    }
  }
  if (b.empty()) b.push_back(0);
  if (m.outside.is_null()) check_budget_limit(f, "budgets", reg.get(kind, m.method), b);
  return b;
}

// "options": read by the method's own description (MethodEntry::parse_options).
json parse_method_options(const Fields& f, const MethodSpec& m, const MethodRegistry& reg) {
  if (!m.outside.is_null()) f.fail("options", "an outside method takes its settings through its command");
  const MethodEntry* e = m.kinds.empty() ? nullptr : reg.find(m.kinds.front(), m.method);
  if (!e || !e->parse_options) f.fail("options", fmt::format("method '{}' takes no options", m.method));
  return e->parse_options(f.object("options"));
}

MethodSpec parse_method(const json& v, const std::string& source, const std::string& path,
                        const std::vector<OutputKind>& sweep_kinds, const MethodRegistry& reg,
                        const std::string& sweep_dir) {
  MethodSpec m;
  const json obj = v.is_string() ? json{{"name", v}} : v;
  const Fields f(obj, source, path);
  m.name = f.string("name");
  if (!is_safe_name(m.name)) f.fail("name", "must be 1-64 letters, digits and _-.+ (it names output files)");
  if (f.has("command")) m.outside = external_json(parse_external(f, sweep_dir));  // registry_for registered it
  m.method = m.outside.is_null() ? f.string("method", m.name) : m.name;
  m.kinds = parse_method_kinds(f, m.method, sweep_kinds, reg);
  for (const auto& k : m.kinds) m.budgets[k] = parse_method_budgets(f, m, k, reg);
  if (f.has("options")) m.options = parse_method_options(f, m, reg);
  f.finish();
  return m;
}

}  // namespace

namespace {

// "scene": a file name (relative to the sweep's folder) or an inline object.
void read_base_scene(const Fields& top, const std::string& file, const std::string& sweep_dir, Sweep& s) {
  const json& sc = top.raw("scene");
  if (sc.is_string()) {
    const fs::path p(sc.get<std::string>());
    s.scene_source = p.is_absolute() ? p.string() : (fs::path(sweep_dir) / p).string();
    const std::string text = read_text_file(s.scene_source);
    s.base_scene = json::parse(text, nullptr, false);
    if (s.base_scene.is_discarded()) throw InputError(fmt::format("{}: not valid JSON", s.scene_source));
    s.base_dir = directory_of(s.scene_source);
  } else if (sc.is_object()) {
    s.scene_source = file + ":scene";
    s.base_scene = sc;
    // The scene files' limit (core/scene/scene.cpp load_scene): every job's cache
    // entry carries its scene.
    if (sc.dump().size() > kMaxInlineSceneBytes)
      top.fail("scene", fmt::format("an inline scene of more than {} MiB (the scene files' limit)", kMaxInlineSceneBytes >> 20));
  } else {
    top.fail("scene", "expected a scene file name or an inline scene object");
  }
}

std::vector<OutputKind> parse_kinds(const Fields& top) {
  if (!top.has("kinds")) return {OutputKind::Image, OutputKind::Psi};
  std::vector<OutputKind> out;
  for (const auto& k : top.array("kinds")) out.push_back(parse_kind(top, "kinds", k));
  return out;
}

void parse_methods(const Fields& top, const std::string& file, const std::string& sweep_dir, const MethodRegistry& reg,
                   Sweep& s) {
  const json& methods = top.array("methods");
  std::set<std::string> outside;  // the names of the entries that run a program
  for (const auto& v : methods)
    if (v.is_object() && v.contains("command") && v.contains("name") && v.at("name").is_string())
      outside.insert(v.at("name").get<std::string>());
  for (size_t i = 0; i < methods.size(); ++i) {
    MethodSpec m = parse_method(methods[i], file, fmt::format("methods.{}", i), s.kinds, reg, sweep_dir);
    // An outside method runs from its own entry (its command, its budget
    // rules); another entry naming it as its "method" would run it without them.
    if (m.outside.is_null() && m.method != m.name && outside.count(m.method))
      top.fail(fmt::format("methods.{}.method", i),
               fmt::format("'{}' is an outside method: list its budgets in its own entry", m.method));
    for (const auto& k : m.kinds)
      if (std::find(s.kinds.begin(), s.kinds.end(), k) == s.kinds.end())
        top.fail(fmt::format("methods.{}.kinds", i), fmt::format("kind '{}' is not in the sweep's kinds", to_string(k)));
    // The name names the rows' output files (configs/<id>/<kind>_<name>_<budget>.exr):
    // two entries of one kind and name would write one file.
    for (size_t e = 0; e < s.methods.size(); ++e)
      for (const auto& k : m.kinds)
        if (s.methods[e].name == m.name &&
            std::find(s.methods[e].kinds.begin(), s.methods[e].kinds.end(), k) != s.methods[e].kinds.end())
          top.fail(fmt::format("methods.{}.name", i),
                   fmt::format("'{}' is already the name of methods.{} for kind '{}' (it names the output files): "
                               "give each entry its own name", m.name, e, to_string(k)));
    s.methods.push_back(std::move(m));
  }
}

ReferenceSpec parse_reference(const Fields& r, OutputKind kind, const std::string& file,
                              const MethodRegistry& reg) {
  ReferenceSpec rs;
  rs.method = r.string("method", kind == OutputKind::Image ? "pathtracer" : "photon_count");
  try {
    const MethodEntry& e = reg.get(kind, rs.method);
    if (e.make()->deterministic()) r.fail("method", "a reference must be a Monte Carlo method (its noise floor comes from its variance)");
  } catch (const InputError& e) {
    if (std::string(e.what()).find(file) == 0) throw;
    r.fail("method", e.what());
  }
  rs.budget = static_cast<uint64_t>(r.integer("budget", 1, 1000000000000000LL));
  check_budget_limit(r, "budget", reg.get(kind, rs.method), {rs.budget});
  rs.seed = static_cast<uint64_t>(r.integer("seed", 0, 1LL << 62, 1));
  rs.target_noise = r.number("target_noise", 0.0);
  require_range(r, "target_noise", rs.target_noise, 0, 1, false, true);
  rs.max_budget = static_cast<uint64_t>(r.integer("max_budget", 1, 1000000000000000LL, 0));
  if (rs.target_noise == 0 && rs.max_budget != 0) r.fail("max_budget", "only meaningful with target_noise");
  if (rs.max_budget && rs.max_budget < rs.budget) r.fail("max_budget", "must be at least budget (the pilot's)");
  check_budget_limit(r, "max_budget", reg.get(kind, rs.method), {rs.max_budget});
  rs.chunks = static_cast<uint64_t>(r.integer("chunks", 1, kMaxChunks, 1));
  rs.max_chunks = static_cast<uint64_t>(r.integer("max_chunks", 1, kMaxChunks, 0));
  if (rs.max_chunks && rs.target_noise == 0) r.fail("max_chunks", "only meaningful with target_noise (else give chunks)");
  if (rs.max_chunks && rs.max_budget) r.fail("max_chunks", "give max_budget (one run) or max_chunks (runs of budget each), not both");
  if (rs.target_noise > 0 && rs.chunks > 1) r.fail("chunks", "with target_noise the chunk count follows from it: give max_chunks");
  if (rs.target_noise > 0 && rs.max_budget == 0 && rs.max_chunks == 0)
    r.fail("max_budget", "required with target_noise (the most the reference may cost), or max_chunks");
  r.finish();
  return rs;
}

// References: only for the kinds some method needs (every kind given, for a
// sweep of references only).
void parse_references(const Fields& top, const std::string& file, const MethodRegistry& reg, Sweep& s) {
  const bool no_methods = s.methods.empty();
  const json no_refs = json::object();
  const Fields refs = top.has("reference") ? top.object("reference") : Fields(no_refs, file, "reference");
  for (const auto& kind : s.kinds) {
    bool used = false;
    for (const auto& m : s.methods) used |= std::find(m.kinds.begin(), m.kinds.end(), kind) != m.kinds.end();
    const std::string k = to_string(kind);
    if (!refs.has(k)) {
      if (used) refs.fail(k, "required field is missing (the reference method, budget and seed for this kind)");
      continue;
    }
    const ReferenceSpec rs = parse_reference(refs.object(k), kind, file, reg);
    if (used || no_methods) s.reference[kind] = rs;
  }
  refs.finish();
  if (no_methods && s.reference.empty())
    top.fail("methods", "needs at least one method, or a reference block to make references only");
}

// A Monte Carlo method run with its reference's seed replays the reference's
// first samples: its error against the reference would be too small.
void check_seeds_independent(const Fields& top, const Sweep& s) {
  for (size_t i = 0; i < s.methods.size(); ++i)
    for (const auto& k : s.methods[i].kinds) {
      const auto it = s.reference.find(k);
      if (it == s.reference.end() || it->second.method != s.methods[i].method) continue;
      const ReferenceSpec& r = it->second;
      for (uint64_t c = 0; c < std::max(r.chunks, r.max_chunks); ++c)
        if (chunk_seed(r.seed, c) == s.seed)
          top.fail("seed", fmt::format("equals the seed of the {} reference{}; method '{}' would not be independent "
                                       "of its reference", to_string(k), c ? fmt::format("'s chunk {}", c) : "", s.methods[i].name));
    }
}

MetricsSpec parse_metrics(const Fields& m) {
  MetricsSpec out;
  if (m.has("psi_axis_bins")) {
    if (m.has("psi_axis_radius")) m.fail("psi_axis_bins", "give psi_axis_radius or psi_axis_bins, not both");
    out.psi_axis_bins = static_cast<int>(m.integer("psi_axis_bins", 0, 1000000, 1));
    out.psi_axis_radius = 0;
  } else {
    out.psi_axis_radius = m.number("psi_axis_radius", out.psi_axis_radius);
    require_range(m, "psi_axis_radius", out.psi_axis_radius, 0, 1e9, false);
  }
  out.floor_fraction = m.number("floor_fraction", 1e-2);
  require_range(m, "floor_fraction", out.floor_fraction, 0, 1, true, true);
  out.above_noise_factor = m.number("above_noise_factor", 3);
  require_range(m, "above_noise_factor", out.above_noise_factor, 0, 1e6, true);
  out.resolve_width = m.number("resolve_width", 0.05);
  require_range(m, "resolve_width", out.resolve_width, 0, 10, true);
  out.resolve_fraction = m.number("resolve_fraction", 0.1);
  require_range(m, "resolve_fraction", out.resolve_fraction, 0, 10, false);
  m.finish();
  return out;
}

// A method's budgets as the sweep runs them: a budget 0 ("the scene's value,
// or the method's default") is written as the value it stands for, unless an
// axis varies its field (then the rows say it per configuration).
std::vector<uint64_t> resolved_budgets(const Sweep& s, OutputKind kind, const MethodSpec& m,
                                       const MethodRegistry& reg, std::optional<Scene>& base) {
  std::vector<uint64_t> out = m.budgets.at(kind);
  const MethodEntry* e = m.outside.is_null() ? reg.find(kind, m.method) : nullptr;
  if (!e) return out;
  for (auto& b : out) {
    if (b != 0) continue;
    if (e->budget_field.empty()) {
      b = e->default_budget;
      continue;
    }
    for (const auto& ax : s.axes)
      if (std::find(ax.fields.begin(), ax.fields.end(), e->budget_field) != ax.fields.end()) return out;
    if (!base) base = parse_scene(s.base_scene, s.scene_source, s.base_dir, s.set);
    const json* v = json_get(base->effective, e->budget_field);
    if (v && v->is_number_integer() && v->get<int64_t>() > 0) b = v->get<uint64_t>();
  }
  return out;
}

// The sweep as run, every default written out.
json as_run_record(const json& j, const Sweep& s, const MethodRegistry& reg) {
  json a = j;
  a["scene_file"] = s.scene_source;
  a["design"] = s.design;
  a["scene"] = s.base_scene;
  a["kinds"] = s.kinds;
  a["seed"] = s.seed;
  a["methods"] = json::array();
  std::optional<Scene> base;
  for (const auto& m : s.methods) {
    json budgets = json::object();
    for (const auto& [k, b] : m.budgets) budgets[to_string(k)] = resolved_budgets(s, k, m, reg, base);
    json e = {{"name", m.name}, {"kinds", m.kinds}, {"budgets", budgets}};
    if (m.method != m.name) e["method"] = m.method;
    if (!m.options.is_null()) e["options"] = m.options;
    if (!m.outside.is_null()) e.update(m.outside);
    a["methods"].push_back(e);
  }
  a["reference"] = json::object();
  for (const auto& [kind, r] : s.reference) {
    json& e = a["reference"][to_string(kind)];
    e = {{"method", r.method}, {"budget", r.budget}, {"seed", r.seed}};
    if (r.target_noise > 0) {
      e["target_noise"] = r.target_noise;
      e[r.max_chunks ? "max_chunks" : "max_budget"] = r.max_chunks ? r.max_chunks : r.max_budget;
    }
    if (r.chunks > 1) e["chunks"] = r.chunks;
  }
  a["metrics"] = metrics_spec_json(s.metrics);
  return a;
}

}  // namespace

Sweep parse_sweep(const json& j, const std::string& file, const std::string& base_dir, const MethodRegistry& reg) {
  Sweep s;
  s.file = file;
  s.base_dir = base_dir;
  const Fields top(j, file, "");
  s.name = top.string("name");
  if (!is_safe_name(s.name))
    top.fail("name", "must be 1-64 letters, digits and _-.+ (it names the output folder and cluster jobs)");
  top.string("description", "");
  top.boolean("paper_table", false);  // read by the report: put the paper's published RMS next to these rows
  read_base_scene(top, file, base_dir, s);
  if (top.has("set"))
    for (const auto& v : top.array("set")) {
      if (!v.is_string()) top.fail("set", "expected strings \"field=value\"");
      s.set.push_back(v.get<std::string>());
    }
  s.design = top.choice("design", {"product", "one_at_a_time"}, "product");
  if (top.has("axes")) {
    const json& axes = top.array("axes");
    for (size_t i = 0; i < axes.size(); ++i) s.axes.push_back(parse_axis(Fields(axes[i], file, fmt::format("axes.{}", i))));
  }
  s.kinds = parse_kinds(top);
  s.seed = static_cast<uint64_t>(top.integer("seed", 0, 1LL << 62, 2));
  // No methods: a sweep of references only (made ahead, e.g. on a cluster;
  // `compare reference` is one).
  parse_methods(top, file, base_dir, reg, s);
  parse_references(top, file, reg, s);
  check_seeds_independent(top, s);
  if (top.has("metrics")) s.metrics = parse_metrics(top.object("metrics"));
  top.finish();
  s.as_run = as_run_record(j, s, reg);
  return s;
}

Sweep load_sweep(const std::string& path, const MethodRegistry& reg) {
  const std::string text = read_text_file(path);
  const json j = json::parse(text, nullptr, false);
  if (j.is_discarded()) throw InputError(fmt::format("{}: not valid JSON", path));
  return parse_sweep(j, path, directory_of(path), reg);
}

namespace {

// A field's value in a parsed scene: the effective scene's own, else the
// derived block's (sigma_s of a scene written with sigma_t and albedo).
json field_value(const Scene& sc, const std::string& field) {
  if (const json* node = json_get(sc.effective, field)) return *node;
  const json d = sc.derived();
  const std::string last = field.substr(field.rfind('.') + 1);
  return field.rfind("medium.", 0) == 0 && d.contains(last) ? d.at(last) : json(nullptr);
}

Config make_config(const Sweep& s, size_t c, int digits, json params, std::vector<std::string> overrides) {
  Config cfg;
  cfg.index = static_cast<int>(c);
  cfg.params = std::move(params);
  cfg.overrides = std::move(overrides);
  const std::string source = fmt::format("{} (configuration {})", s.scene_source, c);
  cfg.scene = parse_scene(s.base_scene, source, s.base_dir, cfg.overrides);
  json key = cfg.scene.effective;
  key.erase("name");
  key.erase("description");
  cfg.id = fmt::format("c{:0{}d}-{}", c, digits, hash_json(key).substr(0, 8));
  return cfg;
}

std::vector<Config> expand_one_at_a_time(const Sweep& s) {
  size_t n = 1;
  for (const auto& a : s.axes) n += a.values.size();
  if (n > 100000) throw InputError(fmt::format("{}: axes: more than 100000 configurations", s.file));
  const int digits = std::max<int>(2, static_cast<int>(std::to_string(n - 1).size()));
  std::vector<Config> out;
  // The base: every axis field at the base scene's value, so that each
  // parameter's plot has its working point.
  out.push_back(make_config(s, 0, digits, json::object(), s.set));
  for (const auto& a : s.axes)
    for (const auto& f : a.fields) out[0].params[f] = field_value(out[0].scene, f);
  for (const auto& a : s.axes)
    for (const auto& vals : a.values) {
      json params = json::object();
      std::vector<std::string> ov = s.set;
      for (size_t f = 0; f < a.fields.size(); ++f) {
        params[a.fields[f]] = vals[f];
        ov.push_back(a.fields[f] + "=" + vals[f].dump());
      }
      Config cfg = make_config(s, out.size(), digits, std::move(params), std::move(ov));
      bool same = false;  // a value equal to the base's adds nothing
      for (const auto& o : out) same |= o.scene.effective == cfg.scene.effective;
      if (!same) out.push_back(std::move(cfg));
    }
  return out;
}

}  // namespace

std::vector<Config> expand(const Sweep& s) {
  if (s.design == "one_at_a_time") return expand_one_at_a_time(s);
  size_t n = 1;
  for (const auto& a : s.axes) {
    n *= a.values.size();
    if (n > 100000) throw InputError(fmt::format("{}: axes: more than 100000 configurations", s.file));
  }
  std::vector<Config> out;
  const int digits = std::max<int>(2, static_cast<int>(std::to_string(n - 1).size()));
  for (size_t c = 0; c < n; ++c) {
    json params = json::object();
    std::vector<std::string> overrides = s.set;
    size_t rest = c;  // the last axis varies fastest
    std::vector<size_t> pick(s.axes.size());
    for (size_t i = s.axes.size(); i-- > 0;) {
      pick[i] = rest % s.axes[i].values.size();
      rest /= s.axes[i].values.size();
    }
    for (size_t i = 0; i < s.axes.size(); ++i)
      for (size_t f = 0; f < s.axes[i].fields.size(); ++f) {
        const json& v = s.axes[i].values[pick[i]][f];
        params[s.axes[i].fields[f]] = v;
        overrides.push_back(s.axes[i].fields[f] + "=" + v.dump());
      }
    out.push_back(make_config(s, c, digits, std::move(params), std::move(overrides)));
  }
  return out;
}

json metrics_spec_json(const MetricsSpec& m) {
  json j = {{"floor_fraction", m.floor_fraction},
            {"above_noise_factor", m.above_noise_factor},
            {"resolve_width", m.resolve_width},
            {"resolve_fraction", m.resolve_fraction}};
  if (m.psi_axis_bins >= 0)
    j["psi_axis_bins"] = m.psi_axis_bins;
  else
    j["psi_axis_radius"] = m.psi_axis_radius;
  return j;
}

}  // namespace bs::cmp
