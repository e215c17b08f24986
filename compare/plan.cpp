#include "plan.h"

#include <cctype>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <functional>

#include "core/error.h"
#include "core/fileio.h"
#include "cache.h"
#include "hash.h"
#include "metrics.h"
#include "reference_chunks.h"

namespace bs::cmp {

using nlohmann::json;

std::string Job::label() const {
  std::string s = fmt::format("{} {} {}", role, kind, method);
  if (budget) s += fmt::format(" {}={}", budget_unit, budget);
  if (chunk >= 0) s += fmt::format(" chunk {}", chunk);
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

bool is_config_id(const std::string& id) {
  const size_t dash = id.find('-');
  return id.size() > 1 && id[0] == 'c' && dash != std::string::npos && dash > 1 &&
         id.find_first_not_of("0123456789", 1) == dash && id.size() == dash + 9 &&
         id.find_first_not_of("0123456789abcdef", dash + 1) == std::string::npos;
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
  const double nf0 = reference_noise_floor(pilot.kind, im.width, im.height, im.channel(ch), &im.channel(ch + ".var"), m,
                                           psi_dr_of(im));
  // Noise falls as 1/sqrt(budget): the budget that reaches the target, 10%
  // over for the pilot's own noise, in whole multiples of the pilot's.
  if (!std::isfinite(nf0)) return r.max_budget;
  const double want = 1.1 * static_cast<double>(r.budget) * (nf0 * nf0) / (r.target_noise * r.target_noise);
  if (want <= static_cast<double>(r.budget)) return r.budget;
  if (want >= static_cast<double>(r.max_budget)) return r.max_budget;
  const uint64_t k = static_cast<uint64_t>(std::ceil(want / static_cast<double>(r.budget)));
  return std::min(k * r.budget, r.max_budget);
}

// Chunks a target-noise reference needs, from the chunks 0..n-1 already in
// the cache (merged as reference_chunks.h merges them, value channel only):
// n when their floor meets the target or n is the cap, else the prediction
// ceil(1.1 n nf^2 / target^2), at least n + 1. 0 while chunk 0 is missing.
// present: n.
uint64_t target_chunks(uint64_t& present, const ReferenceSpec& r, const std::function<Job(uint64_t)>& chunk, const Cache* cache,
                       const MetricsSpec& m) {
  if (!cache) return 0;
  std::vector<double> s1, s2;  // sum n_k mean_k, sum n_k^2 var_k
  double n_total = 0;
  int w = 0, h = 0;
  double dr = 0;
  uint64_t n = 0;
  bool has_var = true;
  for (; n < r.max_chunks; ++n) {
    const Job j = chunk(n);
    const auto res = cache->load(j);
    if (!res) break;
    const std::string ch = value_channel(j.kind);
    const Image& im = res->out;
    const double nk = static_cast<double>(res->samples_done ? res->samples_done : j.budget);
    const auto& mean = im.channel(ch);
    if (n == 0) w = im.width, h = im.height, dr = psi_dr_of(im), s1.assign(mean.size(), 0.0), s2.assign(mean.size(), 0.0);
    if (mean.size() != s1.size()) break;  // a chunk of another raster: recomputed as missing would be
    has_var = has_var && im.channel_index(ch + ".var") >= 0;
    for (size_t p = 0; p < mean.size(); ++p) {
      s1[p] += nk * static_cast<double>(mean[p]);
      if (has_var) s2[p] += nk * nk * static_cast<double>(im.channel(ch + ".var")[p]);
    }
    n_total += nk;
  }
  present = n;
  if (n == 0) return 0;
  std::vector<float> mean(s1.size()), var(s1.size());
  for (size_t p = 0; p < s1.size(); ++p) {
    mean[p] = static_cast<float>(s1[p] / n_total);
    var[p] = static_cast<float>(s2[p] / (n_total * n_total));
  }
  const double nf = reference_noise_floor(chunk(0).kind, w, h, mean, has_var ? &var : nullptr, m, dr);
  if (nf <= r.target_noise || n >= r.max_chunks) return n;
  const double want = std::isfinite(nf) ? std::ceil(1.1 * static_cast<double>(n) * nf * nf / (r.target_noise * r.target_noise))
                                        : static_cast<double>(r.max_chunks);
  return std::min<uint64_t>(r.max_chunks, std::max<uint64_t>(n + 1, static_cast<uint64_t>(std::min(want, 1e15))));
}

struct ReferencePlan {
  std::vector<Job> jobs;  // the jobs to run (all chunks, or the pilot while pending)
  bool pending = false;   // the rows wait: the pilot or more chunks must run first
  std::string label;
};

ReferencePlan plan_reference(const ReferenceSpec& r, const std::string& kind, const Config& cfg, const Sweep& s,
                             const MethodRegistry& reg, const Cache* cache) {
  ReferencePlan out;
  if (!r.chunked()) {
    Job rj = make_job("reference", kind, r.method, r.budget, r.seed, cfg, s, reg);
    if (r.target_noise > 0) {
      const uint64_t b = target_budget(r, rj, cache, s.metrics);
      if (b == 0) out.pending = true;  // rj is the pilot
      else if (b != r.budget) rj = make_job("reference", kind, r.method, b, r.seed, cfg, s, reg);
    }
    out.label = fmt::format("{} {}={} seed={}", r.method, rj.budget_unit, rj.budget, r.seed);
    out.jobs.push_back(std::move(rj));
    return out;
  }
  const auto chunk = [&](uint64_t k) {
    Job j = make_job("reference", kind, r.method, r.budget, chunk_seed(r.seed, k), cfg, s, reg);
    j.chunk = static_cast<int64_t>(k);
    return j;
  };
  uint64_t k_chunks = r.chunks;
  if (r.target_noise > 0) {
    uint64_t present = 0;
    const uint64_t k = target_chunks(present, r, chunk, cache, s.metrics);
    if (k == 0) {
      out.pending = true;  // chunk 0 is the pilot
      k_chunks = 1;
    } else {
      k_chunks = k;
      // More chunks than the cache has: run them, then plan again (the
      // merged floor is measured again, so the count may still grow).
      out.pending = k > present;
    }
  }
  for (uint64_t k = 0; k < k_chunks; ++k) out.jobs.push_back(chunk(k));
  out.label = fmt::format("{} {} chunk{} of {}={} seed={}{}", r.method, k_chunks, k_chunks == 1 ? "" : "s",
                          out.jobs[0].budget_unit, r.budget, r.seed, k_chunks > 1 ? "+" : "");
  return out;
}

}  // namespace

std::vector<std::string> Row::reference_keys() const {
  return ref_keys.empty() ? std::vector<std::string>{ref_key} : ref_keys;
}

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
      ReferencePlan rp = plan_reference(ref->second, kind, cfg, s, reg, cache);
      std::vector<std::string> ref_keys;
      for (Job& j : rp.jobs) ref_keys.push_back(add_job(std::move(j)));
      if (rp.pending) {
        ++p.pending_references;
      } else {
        p.references.push_back({cfg.id, kind, rp.label, ref_keys});
      }
      for (const auto& m : s.methods) {
        const auto b = m.budgets.find(kind);
        if (b == m.budgets.end()) continue;
        for (uint64_t budget : b->second) {
          Job mj = make_job("method", kind, m.name, budget, s.seed, cfg, s, reg);
          Row row{cfg.id, cfg.params, kind, m.name, mj.budget_unit, mj.budget, mj.deterministic ? 0 : mj.seed,
                  "", rp.pending ? std::string() : ref_keys.front(), rp.pending ? std::vector<std::string>() : ref_keys,
                  rp.label};
          row.job_key = add_job(std::move(mj));
          if (!rp.pending) p.rows.push_back(std::move(row));
        }
      }
    }
  }
  return p;
}

json job_to_json(const Job& j) {
  json out = {{"key", j.key},         {"role", j.role},       {"kind", j.kind},         {"method", j.method},
          {"method_version", j.method_version},           {"budget_unit", j.budget_unit},
          {"budget", j.budget},   {"samples", j.samples}, {"seed", j.seed},         {"deterministic", j.deterministic},
          {"scene", j.scene},     {"base_dir", j.base_dir}, {"configs", j.configs}};
  if (j.chunk >= 0) out["chunk"] = j.chunk;
  return out;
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
  j.chunk = v.value("chunk", int64_t{-1});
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
                         {"job_key", r.job_key}, {"ref_key", r.ref_key}, {"ref_keys", r.reference_keys()},
                         {"reference", r.reference}});
  j["references"] = json::array();
  for (const auto& r : p.references)
    j["references"].push_back({{"config_id", r.config_id}, {"kind", r.kind}, {"label", r.label}, {"keys", r.keys}});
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
  for (const auto& c : p.configs)
    if (!is_config_id(c.id)) bad("config id", c.id);
  for (const auto& jb : p.jobs) {
    if (!is_key(jb.key)) bad("job key", jb.key);
    if (!is_safe_name(jb.method)) bad("method name", jb.method);
    if (jb.kind != "image" && jb.kind != "psi") bad("kind", jb.kind);
    for (const auto& c : jb.configs)
      if (!is_config_id(c)) bad("config id", c);
  }
  for (const auto& r : p.references) {
    if (!is_config_id(r.config_id)) bad("config id", r.config_id);
    if (r.kind != "image" && r.kind != "psi") bad("kind", r.kind);
    if (r.keys.empty()) bad("reference keys", "");
    for (const auto& k : r.keys)
      if (!is_key(k) || !p.job_index.count(k)) bad("reference key", k);
  }
  for (const auto& r : p.rows) {
    if (!is_config_id(r.config_id)) bad("config id", r.config_id);
    if (!is_key(r.job_key)) bad("row job_key", r.job_key);
    if (!r.ref_key.empty() && !is_key(r.ref_key)) bad("row ref_key", r.ref_key);
    for (const auto& k : r.ref_keys)
      if (!is_key(k) || !p.job_index.count(k)) bad("row ref_keys entry", k);
    if (!r.ref_keys.empty() && r.ref_keys.front() != r.ref_key) bad("row ref_keys (not led by ref_key)", r.ref_key);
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
    // A plan written before psi_axis_radius carries only psi_axis_bins.
    p.metrics.psi_axis_bins = m.value("psi_axis_bins", -1);
    p.metrics.psi_axis_radius = m.value("psi_axis_radius", p.metrics.psi_axis_bins >= 0 ? 0.0 : 0.1);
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
                        r.value("ref_keys", std::vector<std::string>()), r.at("reference").get<std::string>()});
    for (const auto& r : j.value("references", json::array()))
      p.references.push_back({r.at("config_id").get<std::string>(), r.at("kind").get<std::string>(),
                              r.at("label").get<std::string>(), r.at("keys").get<std::vector<std::string>>()});
    check_plan_names(p, source);
    return p;
  } catch (const json::exception& e) {
    throw InputError(fmt::format("{}: not a valid compare plan: {}", source, e.what()));
  }
}

}  // namespace bs::cmp
