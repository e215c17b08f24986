// What compare's subcommands share: the executor's flags, the outside-method
// gate, loading sweeps and plans, provenance.
#include <fmt/format.h>

#include <beamshaft/version.h>
#include <cstdlib>
#include <filesystem>

#include "commands.h"
#include "compare/methods.h"
#include "compare/reference_target.h"
#include "core/util/error.h"
#include "core/util/fileio.h"
#include "core/util/parallel.h"
#include "core/util/progress.h"

namespace bs::cmp {

namespace fs = std::filesystem;
using nlohmann::json;

std::string default_cache() {
  const char* env = std::getenv("BEAMSHAFT_CACHE");
  return env && *env ? env : "out/cache";
}

ExecFlags::ExecFlags() : cache(default_cache()) {}

void ExecFlags::add_to(CLI::App& c) {
  c.add_option("--cache", cache, "Result cache folder, shared by sweeps; relative paths are from the current directory (env BEAMSHAFT_CACHE)")->capture_default_str();
  c.add_option("--threads", threads, "Worker threads in total (0 = all cores)")->check(CLI::Range(0, 4096));
  c.add_option("--jobs", jobs, "Jobs run at once, each with threads/jobs workers")->check(CLI::Range(1, 4096))->capture_default_str();
  c.add_flag("--quiet", quiet, "No progress output");
  c.add_flag("--allow-commands", allow_commands,
             "Run the sweep's outside-method commands (a sweep file with commands is code: read it first)");
}

std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

json read_json(const std::string& path) {
  const json j = json::parse(read_text_file(path), nullptr, false);
  if (j.is_discarded()) throw InputError(fmt::format("{}: not valid JSON", path));
  return j;
}

std::vector<std::string> outside_commands(const json& sweep_as_run, const std::string& only_method) {
  std::vector<std::string> out;
  for (const auto& m : sweep_as_run.value("methods", json::array())) {
    if (!m.is_object() || !m.contains("command")) continue;
    if (!only_method.empty() && m.value("name", "") != only_method) continue;
    std::string line = m.value("name", "?") + ":";
    for (const auto& a : m.at("command")) line += " " + shell_quote(a.get<std::string>());
    if (m.contains("working_dir")) line += "   (in " + m.at("working_dir").get<std::string>() + ")";
    out.push_back(line);
  }
  return out;
}

void require_allowed(const std::vector<std::string>& cmds, bool allowed, bool quiet, const std::string& source) {
  if (cmds.empty()) return;
  std::string list;
  for (const auto& c : cmds) list += "\n  " + c;
  if (!allowed)
    throw InputError(fmt::format("{}: this sweep runs programs (outside methods):{}\nA sweep file with commands is "
                                 "code: read it, then pass --allow-commands to run them", source, list));
  if (!quiet) fmt::print(stderr, "compare: --allow-commands: this sweep runs these programs:{}\n", list);
}

ExistingCache::ExistingCache(const std::string& dir) {
  if (!fs::is_directory(dir)) return;
  cache_.emplace(dir);
  probe_.emplace(*cache_);
}

Plan load_plan_or_sweep(const std::string& path, const Cache& cache) {
  const json j = read_json(path);
  if (j.contains("jobs")) {
    Plan p = plan_from_json(j, path);
    const auto methods = registry_for(p.sweep, path, directory_of(path));
    for (const Job& job : p.jobs) verify_job_key(job, *methods);  // a plan is a file from elsewhere
    return p;
  }
  const LoadedSweep ls = load_sweep_and_methods(path);
  const CacheProbe probe(cache);
  return make_plan(ls.sweep, expand(ls.sweep), *ls.reg, &probe);
}

LoadedSweep load_sweep_and_methods(const std::string& path) {
  const json j = read_json(path);
  auto reg = registry_for(j, path, directory_of(path));
  Sweep s = parse_sweep(j, path, directory_of(path), *reg);
  return {std::move(reg), std::move(s)};
}

json provenance(const Invocation& inv, const std::string& cache, const std::string& sweep, int threads) {
  return {{"code_version", kCodeVersion},
          {"command", inv.command},
          {"started", inv.started},
          {"finished", utc_now()},
          {"machine", {{"cores", ThreadLimit::hardware_threads()}, {"threads_used", threads > 0 ? threads : ThreadLimit::hardware_threads()}}},
          {"cache_dir", fs::absolute(cache).string()},
          {"sweep_file", sweep}};
}

}  // namespace bs::cmp
