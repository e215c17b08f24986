#pragma once
// Fake methods with known answers, so compare's sweep, cache, metrics and
// resume logic are tested without the real estimators.
//   truth(scene, kind, i) = sigma_s * (1 + i mod 7) + B_l * 1000   (known exactly)
//   FakeMC: truth + rel_sigma * truth / sqrt(budget) * N(0,1), the normal drawn
//     from Sampler(seed, element): a Monte Carlo estimate with known variance
//     (rel_sigma * truth)^2 / budget, written to ".var".
//   FakeDet: truth * (1 + bias), deterministic.
// Every fake counts its runs; `delay_ms` makes runs slow (polling interrupts).
#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <map>
#include <unistd.h>
#include <cmath>
#include <cstdlib>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "compare/methods.h"
#include "core/util/interrupt.h"
#include "core/util/rng.h"

namespace bs::cmp::test {

inline std::pair<int, int> raster(const Scene& s, bool psi) {
  if (psi) return {s.psi.nr, s.psi.nz};
  return {s.require_camera().width(), s.require_camera().height()};
}

inline double truth(const Scene& s, size_t i) {
  return s.medium.sigma_s * (1.0 + static_cast<double>(i % 7)) + s.beams[0].B_l() * 1000.0;
}

struct FakeConfig {
  std::string name;
  bool psi = false;
  bool deterministic = false;
  double bias = 0;        // FakeDet: relative bias; FakeMC: added relative bias
  double rel_sigma = 1;   // FakeMC: per-sample relative standard deviation
  std::string version = "1";
  int delay_ms = 0;
  int interrupt_on_run = 0;  // > 0: this run (1-based) raises the interrupt flag and stops
  // Each run reports base_seconds + 0.001 x its call number: by default a
  // "slow" job (>= 0.2 s), which compare times by its one run, so that run
  // counts count jobs; below 0.2 s compare repeats it for its timing.
  double base_seconds = 1.0;
};

class FakeMethod : public Method {
 public:
  explicit FakeMethod(FakeConfig c) : c_(std::move(c)) {}
  std::string name() const override { return c_.name; }
  bool produces_psi() const override { return c_.psi; }
  bool deterministic() const override { return c_.deterministic; }
  std::string version() const override { return c_.version; }
  RunResult run(const Scene& scene, const RunSettings& st) const override {
    const int call = ++runs;
    RunResult r;
    for (int t = 0; t < c_.delay_ms; t += 5) {
      if (interrupted()) {
        r.interrupted = true;
        return r;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    if (c_.interrupt_on_run == call) {
      set_interrupted(true);
      r.interrupted = true;
      return r;
    }
    const auto [w, h] = raster(scene, c_.psi);
    r.out = Image(w, h);
    const std::string ch = c_.psi ? "psi" : "medium";
    r.out.add_channel(ch);
    if (!c_.deterministic) r.out.add_channel(ch + ".var");  // before taking references: data may move
    auto& v = r.out.data[0];
    std::vector<float>* var = c_.deterministic ? nullptr : &r.out.data[1];
    const double n = static_cast<double>(st.samples ? st.samples : 16);
    for (size_t i = 0; i < v.size(); ++i) {
      const double t = truth(scene, i) * (1 + c_.bias);
      if (c_.deterministic) {
        v[i] = static_cast<float>(t);
        continue;
      }
      Sampler s(st.seed, i, 77);
      const double u1 = std::max(s.next(), 1e-300), u2 = s.next();
      const double g = std::sqrt(-2 * std::log(u1)) * std::cos(2 * M_PI * u2);
      const double se = c_.rel_sigma * truth(scene, i) / std::sqrt(n);
      v[i] = static_cast<float>(t + se * g);
      (*var)[i] = static_cast<float>(se * se);
    }
    r.out.meta["method"] = c_.name;
    r.out.meta["scene"] = scene.effective.dump();  // as the real tools record it (the Psi grid for the region)
    r.samples_done = st.samples;
    r.run_seconds = c_.base_seconds + 0.001 * call;
    return r;
  }
  mutable std::atomic<int> runs{0};

 private:
  FakeConfig c_;
};

// A registry of: image/pathtracer (MC), psi/photon_count (MC), and for both
// kinds "good" (bias 0.01), "bad" (bias 0.2), "stepper" (deterministic, budget
// in narrowbeam.steps / narrowbeam.axis_samples).
struct FakeSet {
  MethodRegistry reg;
  std::map<std::string, std::shared_ptr<FakeMethod>> m;  // key "kind/name"
  int total_runs() const {
    int n = 0;
    for (const auto& [k, f] : m) n += f->runs;
    return n;
  }
  void add(const std::string& kind, FakeConfig c, const std::string& unit, const std::string& field,
           uint64_t default_budget, std::vector<std::string> ignored) {
    c.psi = kind == "psi";
    auto f = std::make_shared<FakeMethod>(c);
    m[kind + "/" + c.name] = f;
    reg.add({*output_kind_from(kind), c.name, unit, field, default_budget, std::move(ignored), [f] { return f; }, 0, nullptr, nullptr});
  }
};

inline std::unique_ptr<FakeSet> make_fakes(int delay_ms = 0, double good_bias = 0.01, double ref_bias = 0,
                                           int interrupt_on_run = 0) {
  auto s = std::make_unique<FakeSet>();
  s->add("image", {"pathtracer", false, false, ref_bias, 1.0, "1", delay_ms, interrupt_on_run}, "spp", "", 64, {"psi", "narrowbeam"});
  s->add("psi", {"photon_count", false, false, ref_bias, 1.0, "1", delay_ms, 0}, "photons", "", 1000, {"camera", "narrowbeam"});
  for (const char* kind : {"image", "psi"}) {
    const std::string k = kind;
    s->add(k, {"good", false, true, good_bias, 0, "1", delay_ms, 0}, "steps", "", 0, {k == "psi" ? "camera" : "psi"});
    s->add(k, {"bad", false, true, 0.2, 0, "1", delay_ms, 0}, "steps", "", 0, {k == "psi" ? "camera" : "psi"});
    s->add(k, {"stepper", false, true, 0.05, 0, "1", delay_ms, 0}, k == "psi" ? "axis_samples" : "steps",
           k == "psi" ? "narrowbeam.axis_samples" : "narrowbeam.steps", 0, {k == "psi" ? "camera" : "psi"});
  }
  return s;
}

// A small scene: 12x8 camera, 10x6 Psi grid.
inline nlohmann::json small_scene() {
  using nlohmann::json;
  json s = {{"name", "fake test scene"}, {"medium", {{"sigma_t", 1.0}, {"albedo", 0.9}}},
            {"phase", {{"type", "gaussian"}, {"B", 0.05}}}};
  s["beams"] = json::array({{{"position", {-4, 0, 0}}, {"direction", {1, 0, 0}}, {"B_l", 0.005}, {"power", 1.0}}});
  s["camera"] = {{"position", {0, 0, 8}}, {"look_at", {0, 0, 0}}, {"up", {0, 1, 0}},
                 {"fov_deg", 60},         {"width", 12},          {"height", 8}};
  s["psi"] = {{"beam", 0}, {"z_max", 8}, {"nz", 6}, {"r_max", 1.6}, {"nr", 10}};
  return s;
}

// A sweep over medium.albedo x phase.B with both kinds, every fake, the Monte
// Carlo fakes at two budgets for error against time.
inline nlohmann::json test_sweep() {
  nlohmann::json j = {{"name", "fake"}, {"scene", small_scene()}, {"seed", 2}};
  j["axes"] = nlohmann::json::parse(R"([{"field": "medium.albedo", "values": [0.5, 0.9]},
                                       {"field": "phase.B", "values": [0.02, 0.05]}])");
  j["methods"] = nlohmann::json::parse(R"(["good", "bad",
      {"name": "stepper", "budgets": {"image": [8, 32], "psi": [64]}},
      {"name": "pathtracer", "budgets": [4, 16]},
      {"name": "photon_count", "budgets": [100]}])");
  j["reference"] = nlohmann::json::parse(R"({"image": {"method": "pathtracer", "budget": 256, "seed": 1},
                                            "psi": {"method": "photon_count", "budget": 4000, "seed": 1}})");
  return j;
}

// The names of the folders in a folder, sorted.
inline std::vector<std::string> listing_dirs(const std::string& dir) {
  std::vector<std::string> out;
  for (const auto& e : std::filesystem::directory_iterator(dir))
    if (e.is_directory()) out.push_back(e.path().filename().string());
  std::sort(out.begin(), out.end());
  return out;
}

// A fresh empty folder under the system temp dir, made by mkdtemp: /tmp is
// shared, so a predictable name could be a link someone else planted.
// Removed when the test program exits.
inline std::string temp_dir(const std::string& tag) {
  namespace fs = std::filesystem;
  struct Made {
    std::vector<std::string> dirs;
    ~Made() {
      std::error_code ec;
      for (const auto& d : dirs) fs::remove_all(d, ec);
    }
  };
  static Made made;
  std::string tmpl = (fs::temp_directory_path() / ("bs-cmp-" + tag + "-XXXXXX")).string();
  if (::mkdtemp(tmpl.data()) == nullptr) throw std::runtime_error("mkdtemp failed for " + tmpl);
  made.dirs.push_back(tmpl);
  return tmpl;
}

}  // namespace bs::cmp::test
