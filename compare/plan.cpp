#include "plan.h"

#include <cctype>

#include <fmt/format.h>

#include <algorithm>
#include <functional>

#include <set>

#include "core/util/error.h"
#include "core/util/fileio.h"
#include "hash.h"
#include "core/util/json_path.h"
#include "json_record.h"
#include "reference_chunks.h"

namespace bs::cmp {

using nlohmann::json;

std::string Job::label() const {
  std::string s = fmt::format("{} {} {}", to_string(role), to_string(kind), method);
  if (budget) s += fmt::format(" {}={}", budget_unit, budget);
  if (chunk >= 0) s += fmt::format(" chunk {}", chunk);
  if (!options.is_null()) s += " options=" + options.dump();
  if (!deterministic) s += fmt::format(" seed={}", seed);
  return s;
}

const Job& Plan::job(const std::string& key) const {
  const auto it = job_index.find(key);
  if (it == job_index.end()) throw std::out_of_range("no job with key " + key);
  return jobs[it->second];
}

namespace {

// Content hashes of OBJ files, each file read once per sweep.
class FileHashes {
 public:
  const std::string& of(const std::string& path) {
    auto it = hashes_.find(path);
    if (it == hashes_.end()) it = hashes_.emplace(path, hash_hex(read_text_file(path))).first;
    return it->second;
  }

 private:
  std::map<std::string, std::string> hashes_;
};

// The OBJ files an effective scene names, as it records them (absolute).
std::vector<std::string> mesh_files(const json& scene) {
  std::vector<std::string> out;
  for (const auto& shape : scene.at("geometry"))
    if (shape.value("type", "") == "obj") out.push_back(shape.at("file").get<std::string>());
  return out;
}

// files: the OBJ files the job renders, resolved.
std::string cache_key(const Job& job, const MethodEntry& e, const std::vector<std::string>& files, FileHashes& hashes) {
  json s = job.scene;
  s.erase("name");
  s.erase("description");
  for (const auto& b : e.ignored_scene_blocks) s.erase(b);
  json hashed = json::object();
  if (s.contains("geometry"))
    for (const auto& f : files) hashed[f] = hashes.of(f);
  json k = {{"format", kCacheFormat}, {"kind", job.kind},       {"method", job.method},
            {"method_version", job.method_version},             {"budget", job.budget},
            {"samples", job.samples},   {"scene", s},           {"files", hashed}};
  if (!job.deterministic) k["seed"] = job.seed;
  if (!job.options.is_null()) k["options"] = job.options;  // absent for the defaults: their keys stay
  return hash_json(k);
}

}  // namespace

std::string expected_key(const Job& job, const MethodRegistry& reg, const Scene& scene) {
  // The files as the parsed scene resolved them (against job.base_dir), the
  // ones the method will read, not the job's text: a plan from elsewhere may
  // name an OBJ by a relative path.
  std::vector<std::string> files;
  for (const auto& shape : scene.shapes)
    if (shape.kind == ShapeSpec::Kind::Mesh) files.push_back(shape.file);
  FileHashes hashes;
  return cache_key(job, reg.get(job.kind, job.method), files, hashes);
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

struct ReferencePlan {
  std::vector<Job> jobs;  // the jobs to run (all chunks, or the pilot while pending)
  bool pending = false;   // the rows wait: the pilot or more chunks must run first
  std::string label;
};

// One sweep's planning: the jobs of its configurations, each scene taken as
// parsed once by the sweep (a budget written into its field, never parsed
// again) and each OBJ hashed once.
class Planner {
 public:
  Planner(const Sweep& s, const MethodRegistry& reg, const ReferenceProbe* probe) : s_(s), reg_(reg), probe_(probe) {}
  Job job(JobRole role, OutputKind kind, const std::string& method, uint64_t budget, uint64_t seed,
          const Config& cfg, const json& options = nullptr);
  ReferencePlan reference(const ReferenceSpec& r, OutputKind kind, const Config& cfg);

 private:
  uint64_t scene_budget(const MethodEntry& e, const Config& cfg) const;
  void check_budget_field(const MethodEntry& e, uint64_t budget, const Config& cfg);
  ReferencePlan chunked_reference(const ReferenceSpec& r, OutputKind kind, const Config& cfg);

  const Sweep& s_;
  const MethodRegistry& reg_;
  const ReferenceProbe* probe_;
  FileHashes hashes_;
  std::set<std::pair<std::string, uint64_t>> checked_;  // (budget field, budget) the scene parser accepted
};

// A budget 0 with a budget field: the scene's own value.
uint64_t Planner::scene_budget(const MethodEntry& e, const Config& cfg) const {
  const json* v = json_get(cfg.scene.effective, e.budget_field);
  if (!v || !v->is_number_integer())
    throw InputError(fmt::format("{}: {}: the scene has no integer {} to take method '{}''s budget from", s_.file,
                                 cfg.id, e.budget_field, e.name));
  return v->get<uint64_t>();
}

// The scene parser's verdict on a budget in its field (its range), asked
// once per field and value: the field's checks do not depend on the rest of
// the scene.
void Planner::check_budget_field(const MethodEntry& e, uint64_t budget, const Config& cfg) {
  if (!checked_.insert({e.budget_field, budget}).second) return;
  std::vector<std::string> ov = cfg.overrides;
  ov.push_back(fmt::format("{}={}", e.budget_field, budget));
  (void)parse_scene(s_.base_scene, cfg.scene.source, s_.base_dir, ov);
}

Job Planner::job(JobRole role, OutputKind kind, const std::string& method, uint64_t budget,
                 uint64_t seed, const Config& cfg, const json& options) {
  const MethodEntry& e = reg_.get(kind, method);
  const auto m = reg_.instance(kind, method, options);
  Job j;
  if (options.is_object() && !options.empty()) j.options = options;
  j.role = role;
  j.kind = kind;
  j.method = method;
  j.method_version = m->version();
  j.deterministic = m->deterministic();
  j.budget_unit = e.budget_unit;
  j.seed = seed;
  j.base_dir = s_.base_dir;
  j.scene = cfg.scene.effective;
  if (!e.budget_field.empty()) {
    if (budget == 0) budget = scene_budget(e, cfg);
    else check_budget_field(e, budget, cfg);
    // As the field reader records an integer (core/scene/json_fields.h).
    json_set(j.scene, e.budget_field, json(static_cast<long long>(budget)));
    j.samples = 0;
  } else {
    if (budget == 0) budget = e.default_budget;
    j.samples = budget;
  }
  j.budget = budget;
  j.configs = {cfg.id};
  j.key = cache_key(j, e, j.scene.contains("geometry") ? mesh_files(j.scene) : std::vector<std::string>{}, hashes_);
  return j;
}

ReferencePlan Planner::reference(const ReferenceSpec& r, OutputKind kind, const Config& cfg) {
  if (r.chunked()) return chunked_reference(r, kind, cfg);
  ReferencePlan out;
  Job rj = job(JobRole::Reference, kind, r.method, r.budget, r.seed, cfg);
  if (r.target_noise > 0) {
    const uint64_t b = probe_ ? probe_->target_budget(r, rj, s_.metrics) : 0;
    if (b == 0) out.pending = true;  // rj is the pilot
    else if (b != r.budget) rj = job(JobRole::Reference, kind, r.method, b, r.seed, cfg);
  }
  out.label = fmt::format("{} {}={} seed={}", r.method, rj.budget_unit, rj.budget, r.seed);
  out.jobs.push_back(std::move(rj));
  return out;
}

ReferencePlan Planner::chunked_reference(const ReferenceSpec& r, OutputKind kind, const Config& cfg) {
  ReferencePlan out;
  const auto chunk = [&](uint64_t k) {
    Job j = job(JobRole::Reference, kind, r.method, r.budget, chunk_seed(r.seed, k), cfg);
    j.chunk = static_cast<int64_t>(k);
    return j;
  };
  uint64_t k_chunks = r.chunks;
  if (r.target_noise > 0) {
    uint64_t present = 0;
    const uint64_t k = probe_ ? probe_->target_chunks(present, r, chunk, s_.metrics) : 0;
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

Plan make_plan(const Sweep& s, const std::vector<Config>& configs, const MethodRegistry& reg,
               const ReferenceProbe* probe) {
  Planner planner(s, reg, probe);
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
      if (kind == OutputKind::Image && !cfg.scene.camera)
        throw InputError(fmt::format("{}: {}: kind 'image' needs a camera in the scene", s.file, cfg.id));
      ReferencePlan rp = planner.reference(ref->second, kind, cfg);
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
          Job mj = planner.job(JobRole::Method, kind, m.method, budget, s.seed, cfg, m.options);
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

namespace {

// The plan file's fields, one table per struct (json_record.h).
constexpr auto kJobFields = std::make_tuple(
    json_field("key", &Job::key), json_field("role", &Job::role), json_field("kind", &Job::kind),
    json_field("method", &Job::method), json_field("method_version", &Job::method_version),
    json_field("budget_unit", &Job::budget_unit), json_field("budget", &Job::budget),
    json_field("samples", &Job::samples), json_field("seed", &Job::seed),
    json_field("deterministic", &Job::deterministic), json_field("scene", &Job::scene),
    json_field("base_dir", &Job::base_dir), json_field("configs", &Job::configs));
// Row::ref_keys is written as reference_keys() and read optionally (a plan
// older than chunked references has ref_key alone).
constexpr auto kRowFields = std::make_tuple(
    json_field("config_id", &Row::config_id), json_field("params", &Row::params), json_field("kind", &Row::kind),
    json_field("method", &Row::method), json_field("budget_unit", &Row::budget_unit),
    json_field("budget", &Row::budget), json_field("seed", &Row::seed), json_field("job_key", &Row::job_key),
    json_field("ref_key", &Row::ref_key), json_field("reference", &Row::reference));
constexpr auto kConfigFields = std::make_tuple(
    json_field("id", &PlannedConfig::id), json_field("index", &PlannedConfig::index),
    json_field("params", &PlannedConfig::params), json_field("scene", &PlannedConfig::scene),
    json_field("base_dir", &PlannedConfig::base_dir));
constexpr auto kReferenceFields = std::make_tuple(
    json_field("config_id", &PlannedReference::config_id), json_field("kind", &PlannedReference::kind),
    json_field("label", &PlannedReference::label), json_field("keys", &PlannedReference::keys));

template <class S, class Table>
json to_json_by(const S& s, const Table& t) {
  json j = json::object();
  write_fields(s, j, t);
  return j;
}

template <class S, class Table>
S from_json_by(const json& j, const Table& t) {
  S s;
  read_fields(j, s, t);
  return s;
}

}  // namespace

json row_columns_json(const Row& r) {
  json j = to_json_by(r, kRowFields);
  for (const char* k : {"job_key", "ref_key", "seed"}) j.erase(k);  // the cache's business; a row's seed is null when deterministic
  return j;
}

namespace {

json row_to_json(const Row& r) {
  json j = to_json_by(r, kRowFields);
  j["ref_keys"] = r.reference_keys();
  return j;
}

Row row_from_json(const json& v) {
  Row r = from_json_by<Row>(v, kRowFields);
  r.ref_keys = v.value("ref_keys", std::vector<std::string>());
  return r;
}

}  // namespace

// Job::chunk is written for a chunk of a reference only (-1 otherwise),
// Job::options for a method run with options other than its defaults.
json job_to_json(const Job& j) {
  json out = to_json_by(j, kJobFields);
  if (j.chunk >= 0) out["chunk"] = j.chunk;
  if (!j.options.is_null()) out["options"] = j.options;
  return out;
}

Job job_from_json(const json& v) {
  Job j = from_json_by<Job>(v, kJobFields);
  j.chunk = v.value("chunk", int64_t{-1});
  j.options = v.value("options", json());
  return j;
}

json plan_to_json(const Plan& p) {
  json j = {{"format", "beamshaft-compare-plan/1"}, {"sweep", p.sweep}, {"pending_references", p.pending_references}};
  j["configs"] = json::array();
  for (const auto& c : p.configs) j["configs"].push_back(to_json_by(c, kConfigFields));
  j["jobs"] = json::array();
  for (const auto& job : p.jobs) j["jobs"].push_back(job_to_json(job));
  j["rows"] = json::array();
  for (const auto& r : p.rows) j["rows"].push_back(row_to_json(r));
  j["references"] = json::array();
  for (const auto& r : p.references) j["references"].push_back(to_json_by(r, kReferenceFields));
  return j;
}

namespace {

// A plan file comes from elsewhere (another user, a cluster's shared folder):
// every key, id and name that becomes a file name or a script word is checked
// against its format before anything uses it.
// (Kinds and roles are checked by their readers, vocabulary.h.)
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
    if (!jb.options.is_null() && (!jb.options.is_object() || jb.options.empty())) bad("job options", jb.options.dump());
    for (const auto& c : jb.configs)
      if (!is_config_id(c)) bad("config id", c);
  }
  for (const auto& r : p.references) {
    if (!is_config_id(r.config_id)) bad("config id", r.config_id);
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
    for (const auto& c : j.at("configs")) p.configs.push_back(from_json_by<PlannedConfig>(c, kConfigFields));
    for (const auto& v : j.at("jobs")) {
      p.job_index[v.at("key").get<std::string>()] = p.jobs.size();
      p.jobs.push_back(job_from_json(v));
    }
    for (const auto& r : j.at("rows")) p.rows.push_back(row_from_json(r));
    for (const auto& r : j.value("references", json::array()))
      p.references.push_back(from_json_by<PlannedReference>(r, kReferenceFields));
    check_plan_names(p, source);
    return p;
  } catch (const json::exception& e) {
    throw InputError(fmt::format("{}: not a valid compare plan: {}", source, e.what()));
  }
}

}  // namespace bs::cmp
