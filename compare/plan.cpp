#include "plan.h"

#include <cctype>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "core/fileio.h"
#include "cache.h"
#include "hash.h"
#include "metrics.h"

namespace bs::cmp {

using nlohmann::json;

std::string Job::label() const {
  std::string s = fmt::format("{} {} {}", role, kind, method);
  if (budget) s += fmt::format(" {}={}", budget_unit, budget);
  if (!deterministic) s += fmt::format(" seed={}", seed);
  return s;
}

const Job& Plan::job(const std::string& key) const {
  const auto it = job_index.find(key);
  if (it == job_index.end()) throw std::out_of_range("no job with key " + key);
  return jobs[it->second];
}

const json* lookup(const json& j, const std::string& path) {
  const json* node = &j;
  size_t a = 0;
  while (node) {
    const size_t b = path.find('.', a);
    const std::string part = path.substr(a, b == std::string::npos ? std::string::npos : b - a);
    if (node->is_object()) {
      node = node->contains(part) ? &(*node)[part] : nullptr;
    } else if (node->is_array()) {
      char* end = nullptr;
      const unsigned long i = std::strtoul(part.c_str(), &end, 10);
      node = (*end == '\0' && i < node->size()) ? &(*node)[i] : nullptr;
    } else {
      node = nullptr;
    }
    if (b == std::string::npos) break;
    a = b + 1;
  }
  return node;
}

std::string cache_key(const Job& job, const MethodEntry& e, const Scene& scene) {
  json s = job.scene;
  s.erase("name");
  s.erase("description");
  for (const auto& b : e.ignored_scene_blocks) s.erase(b);
  json files = json::object();
  if (s.contains("geometry"))
    for (const auto& shape : scene.shapes)
      if (shape.kind == ShapeSpec::Kind::Mesh) files[shape.file] = hash_hex(read_text_file(shape.file));
  json k = {{"format", kCacheFormat}, {"kind", job.kind},       {"method", job.method},
            {"method_version", job.method_version},             {"budget", job.budget},
            {"samples", job.samples},   {"scene", s},           {"files", files}};
  if (!job.deterministic) k["seed"] = job.seed;
  return hash_json(k);
}

std::string expected_key(const Job& job, const MethodRegistry& reg, const Scene& scene) {
  return cache_key(job, reg.get(job.kind, job.method), scene);
}

bool is_key(const std::string& k) {
  return k.size() == 32 && k.find_first_not_of("0123456789abcdef") == std::string::npos;
}

bool is_safe_name(const std::string& n) {
  if (n.empty() || n.size() > 64 || n == "." || n == "..") return false;
  for (unsigned char c : n)
    if (!std::isalnum(c) && c != '_' && c != '-' && c != '.' && c != '+') return false;
  return true;
}

namespace {

Job make_job(const std::string& role, const std::string& kind, const std::string& method, uint64_t budget,
             uint64_t seed, const Config& cfg, const Sweep& sw, const MethodRegistry& reg) {
  const MethodEntry& e = reg.get(kind, method);
  const auto m = reg.instance(kind, method);
  Job j;
  j.role = role;
  j.kind = kind;
  j.method = method;
  j.method_version = m->version();
  j.deterministic = m->deterministic();
  j.budget_unit = e.budget_unit;
  j.seed = seed;
  j.base_dir = sw.base_dir;
  const Scene* scene = &cfg.scene;
  Scene with_budget;
  if (!e.budget_field.empty()) {
    if (budget == 0) {
      const json* v = lookup(cfg.scene.effective, e.budget_field);
      if (!v || !v->is_number_integer())
        throw InputError(fmt::format("{}: {}: the scene has no integer {} to take method '{}''s budget from",
                                     sw.file, cfg.id, e.budget_field, method));
      budget = v->get<uint64_t>();
    }
    std::vector<std::string> ov = cfg.overrides;
    ov.push_back(fmt::format("{}={}", e.budget_field, budget));
    with_budget = parse_scene(sw.base_scene, cfg.scene.source, sw.base_dir, ov);
    scene = &with_budget;
    j.samples = 0;
  } else {
    if (budget == 0) budget = e.default_budget;
    j.samples = budget;
  }
  j.budget = budget;
  j.scene = scene->effective;
  j.configs = {cfg.id};
  j.key = cache_key(j, e, *scene);
  return j;
}

}  // namespace

namespace {

// Reference budget reaching the target noise, from the pilot's noise floor;
// 0 while the pilot is not in the cache.
uint64_t target_budget(const ReferenceSpec& r, const Job& pilot, const Cache* cache, const MetricsSpec& m) {
  if (!cache) return 0;
  const auto res = cache->load(pilot);
  if (!res) return 0;
  const std::string ch = value_channel(pilot.kind);
  const Image& im = res->out;
  if (im.channel_index(ch + ".var") < 0) return r.budget;
  const Region region = make_region(pilot.kind, im.width, im.height, m);
  const double nf0 = compute_metrics(im.channel(ch), nullptr, im.channel(ch), &im.channel(ch + ".var"), region, m).noise_floor;
  // Noise falls as 1/sqrt(budget): the budget that reaches the target, 10%
  // over for the pilot's own noise, in whole multiples of the pilot's.
  if (!std::isfinite(nf0)) return r.max_budget;
  const double want = 1.1 * static_cast<double>(r.budget) * (nf0 * nf0) / (r.target_noise * r.target_noise);
  if (want <= static_cast<double>(r.budget)) return r.budget;
  if (want >= static_cast<double>(r.max_budget)) return r.max_budget;
  const uint64_t k = static_cast<uint64_t>(std::ceil(want / static_cast<double>(r.budget)));
  return std::min(k * r.budget, r.max_budget);
}

}  // namespace

Plan make_plan(const Sweep& s, const std::vector<Config>& configs, const MethodRegistry& reg, const Cache* cache) {
  Plan p;
  p.sweep = s.as_run;
  p.metrics = s.metrics;
  auto add_job = [&](Job j) -> std::string {
    const std::string key = j.key;
    const auto it = p.job_index.find(j.key);
    if (it != p.job_index.end()) {
      auto& c = p.jobs[it->second].configs;
      if (std::find(c.begin(), c.end(), j.configs.front()) == c.end()) c.push_back(j.configs.front());
    } else {
      p.job_index[j.key] = p.jobs.size();
      p.jobs.push_back(std::move(j));
    }
    return key;
  };
  for (const Config& cfg : configs) {
    p.configs.push_back({cfg.id, cfg.index, cfg.params, cfg.scene.effective, s.base_dir});
    for (const auto& kind : s.kinds) {
      const auto ref = s.reference.find(kind);
      if (ref == s.reference.end()) continue;  // no method of this kind
      if (kind == "image" && !cfg.scene.camera)
        throw InputError(fmt::format("{}: {}: kind 'image' needs a camera in the scene", s.file, cfg.id));
      const ReferenceSpec& r = ref->second;
      Job rj = make_job("reference", kind, r.method, r.budget, r.seed, cfg, s, reg);
      bool pending = false;
      if (r.target_noise > 0) {
        const uint64_t b = target_budget(r, rj, cache, s.metrics);
        if (b == 0) {
          add_job(rj);  // the pilot
          pending = true;
          ++p.pending_references;
        } else if (b != r.budget) {
          rj = make_job("reference", kind, r.method, b, r.seed, cfg, s, reg);
        }
      }
      const std::string ref_label = fmt::format("{} {}={} seed={}", r.method, rj.budget_unit, rj.budget, r.seed);
      const std::string ref_key = pending ? std::string() : add_job(std::move(rj));
      for (const auto& m : s.methods) {
        const auto b = m.budgets.find(kind);
        if (b == m.budgets.end()) continue;
        for (uint64_t budget : b->second) {
          Job mj = make_job("method", kind, m.name, budget, s.seed, cfg, s, reg);
          Row row{cfg.id, cfg.params, kind, m.name, mj.budget_unit, mj.budget, mj.deterministic ? 0 : mj.seed,
                  "", ref_key, ref_label};
          row.job_key = add_job(std::move(mj));
          if (!pending) p.rows.push_back(std::move(row));
        }
      }
    }
  }
  return p;
}

json job_to_json(const Job& j) {
  return {{"key", j.key},         {"role", j.role},       {"kind", j.kind},         {"method", j.method},
          {"method_version", j.method_version},           {"budget_unit", j.budget_unit},
          {"budget", j.budget},   {"samples", j.samples}, {"seed", j.seed},         {"deterministic", j.deterministic},
          {"scene", j.scene},     {"base_dir", j.base_dir}, {"configs", j.configs}};
}

Job job_from_json(const json& v) {
  Job j;
  j.key = v.at("key").get<std::string>();
  j.role = v.at("role").get<std::string>();
  j.kind = v.at("kind").get<std::string>();
  j.method = v.at("method").get<std::string>();
  j.method_version = v.at("method_version").get<std::string>();
  j.budget_unit = v.at("budget_unit").get<std::string>();
  j.budget = v.at("budget").get<uint64_t>();
  j.samples = v.at("samples").get<uint64_t>();
  j.seed = v.at("seed").get<uint64_t>();
  j.deterministic = v.at("deterministic").get<bool>();
  j.scene = v.at("scene");
  j.base_dir = v.at("base_dir").get<std::string>();
  j.configs = v.at("configs").get<std::vector<std::string>>();
  return j;
}

json plan_to_json(const Plan& p) {
  json j = {{"format", "beamshaft-compare-plan/1"}, {"sweep", p.sweep}, {"pending_references", p.pending_references}};
  j["configs"] = json::array();
  for (const auto& c : p.configs)
    j["configs"].push_back({{"id", c.id}, {"index", c.index}, {"params", c.params}, {"scene", c.scene},
                            {"base_dir", c.base_dir}});
  j["jobs"] = json::array();
  for (const auto& job : p.jobs) j["jobs"].push_back(job_to_json(job));
  j["rows"] = json::array();
  for (const auto& r : p.rows)
    j["rows"].push_back({{"config_id", r.config_id}, {"params", r.params}, {"kind", r.kind}, {"method", r.method},
                         {"budget_unit", r.budget_unit}, {"budget", r.budget}, {"seed", r.seed},
                         {"job_key", r.job_key}, {"ref_key", r.ref_key}, {"reference", r.reference}});
  return j;
}

namespace {

// A plan file comes from elsewhere (another user, a cluster's shared folder):
// every key, id and name that becomes a file name or a script word is checked
// against its format before anything uses it.
void check_plan_names(const Plan& p, const std::string& source) {
  auto bad = [&](const std::string& what, const std::string& v) {
    throw InputError(fmt::format("{}: {} '{}' is not of its format{}", source, what, v,
                                 what.find("key") != std::string::npos ? " (32 hex digits)" : " (letters, digits, _-.+)"));
  };
  static const auto is_config_id = [](const std::string& id) {
    const size_t dash = id.find('-');
    return id.size() > 1 && id[0] == 'c' && dash != std::string::npos && dash > 1 &&
           id.find_first_not_of("0123456789", 1) == dash && id.size() == dash + 9 &&
           id.find_first_not_of("0123456789abcdef", dash + 1) == std::string::npos;
  };
  for (const auto& c : p.configs)
    if (!is_config_id(c.id)) bad("config id", c.id);
  for (const auto& jb : p.jobs) {
    if (!is_key(jb.key)) bad("job key", jb.key);
    if (!is_safe_name(jb.method)) bad("method name", jb.method);
    if (jb.kind != "image" && jb.kind != "psi") bad("kind", jb.kind);
    for (const auto& c : jb.configs)
      if (!is_config_id(c)) bad("config id", c);
  }
  for (const auto& r : p.rows) {
    if (!is_config_id(r.config_id)) bad("config id", r.config_id);
    if (!is_key(r.job_key)) bad("row job_key", r.job_key);
    if (!r.ref_key.empty() && !is_key(r.ref_key)) bad("row ref_key", r.ref_key);
    if (!is_safe_name(r.method)) bad("method name", r.method);
    if (r.kind != "image" && r.kind != "psi") bad("kind", r.kind);
  }
  const std::string name = p.sweep.value("name", "");
  if (!is_safe_name(name)) bad("sweep name", name);
}

}  // namespace

Plan plan_from_json(const json& j, const std::string& source) {
  try {
    if (j.at("format") != "beamshaft-compare-plan/1") throw InputError(fmt::format("{}: not a compare plan", source));
    Plan p;
    p.sweep = j.at("sweep");
    p.pending_references = j.value("pending_references", size_t{0});
    const json& m = p.sweep.at("metrics");
    p.metrics.psi_axis_bins = m.at("psi_axis_bins").get<int>();
    p.metrics.floor_fraction = m.at("floor_fraction").get<double>();
    p.metrics.above_noise_factor = m.at("above_noise_factor").get<double>();
    p.metrics.resolve_width = m.value("resolve_width", 0.05);
    p.metrics.resolve_fraction = m.value("resolve_fraction", 0.1);
    for (const auto& c : j.at("configs"))
      p.configs.push_back({c.at("id").get<std::string>(), c.at("index").get<int>(), c.at("params"), c.at("scene"),
                           c.at("base_dir").get<std::string>()});
    for (const auto& v : j.at("jobs")) {
      p.job_index[v.at("key").get<std::string>()] = p.jobs.size();
      p.jobs.push_back(job_from_json(v));
    }
    for (const auto& r : j.at("rows"))
      p.rows.push_back({r.at("config_id").get<std::string>(), r.at("params"), r.at("kind").get<std::string>(),
                        r.at("method").get<std::string>(), r.at("budget_unit").get<std::string>(),
                        r.at("budget").get<uint64_t>(), r.at("seed").get<uint64_t>(),
                        r.at("job_key").get<std::string>(), r.at("ref_key").get<std::string>(),
                        r.at("reference").get<std::string>()});
    check_plan_names(p, source);
    return p;
  } catch (const json::exception& e) {
    throw InputError(fmt::format("{}: not a valid compare plan: {}", source, e.what()));
  }
}

}  // namespace bs::cmp
