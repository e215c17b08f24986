#pragma once
// The extreme-case matrix of issue 8, shared by every method family's file
// (tests/extreme/test_extreme_<family>.cpp).
//
// Design (not the full Cartesian product, which would be 5*3*4*3*3*6 runs per
// method): a base scene, then
//   * one case per corner value with every other factor at its base value
//     (corner_cases()), and
//   * a small pairwise design: rows pairing the stiffest values of two or three
//     factors at once (pairwise_cases()), chosen so that every pair of
//     "extreme" values of albedo x sigma_t, albedo x B, sigma_t x B_l, B x B_l
//     and density x camera that is physically meaningful appears in some row.
// Every case is a list of --set overrides on the base JSON, so the scene
// format and its override rules (apply_override) are exercised too.
//
// Base: sigma_t = 1 /length, albedo 0.5, Gaussian phase B = 0.1 rad^2, one beam
// from (-2,0,0) along +x with B_l = 0.01 rad^2, camera at (0,0,4) looking at the
// origin (60 deg, 8x6 pixels), Psi grid 8 x 6 bins over z in [0,4], r in [0,1].
#include <catch2/catch.hpp>
#include <cmath>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/util/error.h"
#include "core/estimator.h"
#include "core/scene/scene.h"

namespace bs::extreme {

struct Case {
  std::string name;
  std::vector<std::string> sets;  // --set overrides on base_json()
};

inline nlohmann::json base_json() {
  using J = nlohmann::json;
  const J beam = {{"position", {-2, 0, 0}}, {"direction", {1, 0, 0}}, {"B_l", 0.01}, {"power", 1.0}};
  const J camera = {{"position", {0, 0, 4}}, {"look_at", {0, 0, 0}}, {"up", {0, 1, 0}},
                    {"fov_deg", 60},         {"width", 8},          {"height", 6}};
  return {{"medium", {{"sigma_t", 1.0}, {"albedo", 0.5}}}, {"phase", {{"type", "gaussian"}, {"B", 0.1}}},
          {"beams", J::array({beam})}, {"camera", camera},
          {"psi", {{"beam", 0}, {"z_max", 4}, {"nz", 8}, {"r_max", 1}, {"nr", 6}}}};
}

inline Scene make_scene(const std::vector<std::string>& sets) {
  return parse_scene(base_json(), "extreme", ".", sets);
}

// Density variants (layer axis and knots; tables are piecewise linear, so a
// "jump" is two knots 1e-9 apart).
inline const char* kJumpAlongBeam =
    R"(medium.density={"type":"table","axis":[1,0,0],"h":[-10,0,1e-9,10],"rho":[1e-3,1e-3,1e3,1e3]})";
inline const char* kJumpAcrossBeam =
    R"(medium.density={"type":"table","axis":[0,0,1],"h":[-10,0.2,0.200000001,10],"rho":[1,1,1e-6,1e-6]})";
inline const char* kZeroLayer =
    R"(medium.density={"type":"table","axis":[1,0,0],"h":[-10,-0.5,-0.499999999,0.5,0.500000001,10],"rho":[1,1,0,0,1,1]})";
inline const char* kZeroDensity = R"(medium.density={"type":"constant","rho":0})";
// Optical depth 0 between the medium and the camera: a slab |z| < 0.5 around the beam.
inline const char* kSlab = R"(medium.slab={"z0":-0.5,"z1":0.5})";

inline std::vector<Case> corner_cases() {
  std::vector<Case> c;
  for (const char* a : {"0", "1e-6", "0.5", "0.999999999", "1"}) c.push_back({std::string("albedo=") + a, {std::string("medium.albedo=") + a}});
  for (const char* s : {"1e-6", "1", "1e3"}) c.push_back({std::string("sigma_t=") + s, {std::string("medium.sigma_t=") + s}});
  for (const char* b : {"1e-8", "1e-4", "0.1", "2"}) c.push_back({std::string("B=") + b, {std::string("phase.B=") + b}});
  for (const char* b : {"0", "1e-8", "0.3"}) c.push_back({std::string("B_l=") + b, {std::string("beams.0.B_l=") + b}});
  c.push_back({"density jump 1e6 along the beam", {kJumpAlongBeam}});
  c.push_back({"density jump 1e6 across the beam", {kJumpAcrossBeam}});
  c.push_back({"zero-density layer across the beam", {kZeroLayer}});
  c.push_back({"zero density everywhere", {kZeroDensity}});
  c.push_back({"optical depth 0 to the camera (slab)", {kSlab}});
  c.push_back({"optical depth 200 to the camera", {"camera.position=[0,0,200]", "camera.fov_deg=1"}});
  c.push_back({"camera on the beam axis, beam pointing at it", {"camera.position=[2,0,0]", "camera.look_at=[-2,0,0]"}});
  c.push_back({"camera on the beam axis looking along it", {"camera.position=[0,0,0]", "camera.look_at=[2,0,0]"}});
  c.push_back({"camera inside the boundary tube", {"camera.position=[0,0.02,0]", "camera.look_at=[0,0.02,4]"}});
  c.push_back({"camera behind the source", {"camera.position=[-4,0,0]", "camera.look_at=[0,0,0]"}});
  c.push_back({"camera at the source", {"camera.position=[-2,0,0]", "camera.look_at=[0,0,1]"}});
  return c;
}

inline std::vector<Case> pairwise_cases() {
  return {
      {"albedo=1, sigma_t=1e3", {"medium.albedo=1", "medium.sigma_t=1e3"}},
      {"albedo=1e-6, sigma_t=1e3, B=2", {"medium.albedo=1e-6", "medium.sigma_t=1e3", "phase.B=2"}},
      {"albedo=1, sigma_t=1e-6, B=1e-8", {"medium.albedo=1", "medium.sigma_t=1e-6", "phase.B=1e-8"}},
      {"albedo=1-1e-9, B=2, B_l=0.3", {"medium.albedo=0.999999999", "phase.B=2", "beams.0.B_l=0.3"}},
      {"B=1e-8, B_l=0", {"phase.B=1e-8", "beams.0.B_l=0"}},
      {"B=1e-4, B_l=1e-8, sigma_t=1e3", {"phase.B=1e-4", "beams.0.B_l=1e-8", "medium.sigma_t=1e3"}},
      {"B=2, B_l=0, sigma_t=1e-6", {"phase.B=2", "beams.0.B_l=0", "medium.sigma_t=1e-6"}},
      {"B_l=0, beam at the camera", {"beams.0.B_l=0", "camera.position=[2,0,0]", "camera.look_at=[-2,0,0]"}},
      {"B_l=1e-8, camera in the tube, albedo=1", {"beams.0.B_l=1e-8", "medium.albedo=1", "camera.position=[0,0.02,0]", "camera.look_at=[0,0.02,4]"}},
      {"jump along the beam, camera on the axis", {kJumpAlongBeam, "camera.position=[2,0,0]", "camera.look_at=[-2,0,0]"}},
      {"zero layer, B_l=0, B=1e-4", {kZeroLayer, "beams.0.B_l=0", "phase.B=1e-4"}},
      {"slab, camera behind the source, albedo=1", {kSlab, "medium.albedo=1", "camera.position=[-4,0,0]", "camera.look_at=[0,0,0]"}},
  };
}

inline std::vector<Case> all_cases() {
  std::vector<Case> c = corner_cases();
  for (Case& p : pairwise_cases()) c.push_back(std::move(p));
  return c;
}

// Number of bad (NaN, Inf or negative) values over every channel; names the first.
inline int count_bad(const Image& img, std::string* first = nullptr) {
  int bad = 0;
  for (size_t c = 0; c < img.channels.size(); ++c)
    for (size_t k = 0; k < img.data[c].size(); ++k) {
      const float x = img.data[c][k];
      // pt.state.* are accumulator internals (film.h), not radiance; still must be finite.
      const bool state = img.channels[c].rfind("pt.state.", 0) == 0;
      if (!std::isfinite(x) || (!state && x < 0)) {
        if (bad == 0 && first) *first = img.channels[c] + "[" + std::to_string(k) + "] = " + std::to_string(x);
        ++bad;
      }
    }
  return bad;
}

inline double channel_sum(const Image& img, const std::string& name) {
  double s = 0;
  for (float x : img.channel(name)) s += x;
  return s;
}

inline double channel_max(const Image& img, const std::string& name) {
  double m = 0;
  for (float x : img.channel(name)) m = std::max(m, std::abs(static_cast<double>(x)));
  return m;
}

inline RunSettings quiet(uint64_t samples) {
  RunSettings s;
  s.quiet = true;
  s.samples = samples;
  s.seed = 7;
  return s;
}

// Runs `m` on the case's scene; a method may refuse a scene only with an
// InputError (then *refused holds its message), anything else fails the test.
inline RunResult run_case(const Method& m, const Case& c, uint64_t samples, std::string* refused) {
  const Scene s = make_scene(c.sets);
  try {
    return m.run(s, quiet(samples));
  } catch (const InputError& e) {
    *refused = e.what();
    return {};
  }
}

// run_case for a case the method must take: no refusal, every value finite.
inline RunResult run_finite(const Method& m, const Case& c, uint64_t samples) {
  std::string refused;
  RunResult r = run_case(m, c, samples, &refused);
  INFO("refused: " << refused);
  REQUIRE(refused.empty());
  std::string first;
  const int bad = count_bad(r.out, &first);
  INFO("first bad value: " << first);
  CHECK(bad == 0);
  return r;
}

}  // namespace bs::extreme
