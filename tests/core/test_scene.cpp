// Scene parsing: the example round-trips, defaults are recorded, --set
// overrides (with the medium-form rule), width definitions, and every class
// of bad input is refused with a message naming the file and the field path.
#include <catch2/catch.hpp>
#include <fmt/format.h>

#include <fstream>

#include "bad_scenes.h"
#include "core/util/error.h"
#include "core/scene/scene.h"
#include "tmpdir.h"

using namespace bs;
using nlohmann::json;

namespace {
const std::string kExample = std::string(BS_SOURCE_DIR) + "/scenes/paper_like.json";

json medium_of(const std::string& path, const std::vector<std::string>& sets) {
  return load_scene(path, sets).effective["medium"];
}
}  // namespace

TEST_CASE("scene: the example scene round-trips through its effective JSON", "[scene]") {
  const Scene s = load_scene(kExample);
  CHECK(s.source == kExample);
  CHECK(s.medium.sigma_t == 1.0);
  CHECK(s.medium.sigma_s == Approx(0.95));
  CHECK(s.phase->name() == "gaussian");
  CHECK(s.phase->equivalent_B() == 0.05);
  REQUIRE(s.beams.size() == 1);
  CHECK(s.beams[0].B_l() == 0.005);
  REQUIRE(s.camera);
  CHECK(s.camera->width() == 160);
  CHECK(s.psi.nz == 80);
  CHECK(s.psi.nr == 64);
  // Re-parsing the effective scene gives the same effective scene and values.
  const Scene again = parse_scene(s.effective, "again.json", ".");
  CHECK(again.effective == s.effective);
  CHECK(again.derived() == s.derived());
  // Through a file too, and after overrides (the overrides are baked in).
  test::TempDir dir("roundtrip");
  const Scene o = load_scene(kExample, {"medium.albedo=0.5", "beams.0.B_l=0", "camera.width=32"});
  const std::string f = dir.write("eff.json", o.effective.dump(2));
  const Scene o2 = load_scene(f);
  CHECK(o2.effective == o.effective);
  CHECK(o2.derived() == o.derived());
  CHECK(o2.beams[0].is_delta());
  CHECK(o2.camera->width() == 32);
}

TEST_CASE("scene: defaults are written into the effective scene", "[scene]") {
  test::TempDir dir("defaults");
  dir.write("tet.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\n");
  const json j = {{"medium", {{"sigma_s", 0.5}, {"sigma_a", 0.1}, {"slab", {{"z0", -1}, {"z1", 2}}}}},
                  {"phase", {{"type", "gaussian"}, {"width_deg", 20}, {"width_definition", "fwhm"}}},
                  {"beams", {{{"position", {0, 0, 0}}, {"direction", {0, 0, 2}}, {"B_l", 0}}}},
                  {"camera", {{"position", {5, 0, 0}}, {"look_at", {0, 0, 0}}, {"fov_deg", 30}, {"width", 8},
                              {"height", 6}}},
                  {"geometry", {{{"type", "plane"}, {"point", {0, 0, 3}}, {"normal", {0, 0, -1}}},
                                {{"type", "obj"}, {"file", "tet.obj"}}}}};
  const std::string f = dir.write("scene.json", j.dump());
  const Scene s = load_scene(f);
  const json& e = s.effective;
  CHECK(e["medium"]["density"]["type"] == "constant");
  CHECK(e["medium"]["density"]["rho"] == 1.0);
  CHECK(e["medium"]["density"]["axis"] == json({0.0, 0.0, 1.0}));
  CHECK(e["beams"][0]["power"] == 1.0);
  CHECK(e["camera"]["up"] == json({0.0, 1.0, 0.0}));
  CHECK(e["geometry"][0]["albedo"] == 0.5);
  CHECK(e["geometry"][0]["half_size"] == 1e4);
  CHECK(e["geometry"][1]["scale"] == 1.0);
  CHECK(std::filesystem::path(e["geometry"][1]["file"].get<std::string>()).is_absolute());
  CHECK(e["psi"]["z_max"] == 10.0);
  CHECK(e["narrowbeam"]["m2_variant"] == "paper");
  CHECK(e["medium"].contains("sigma_s"));  // the user's form is kept
  CHECK_FALSE(e["medium"].contains("sigma_t"));
  CHECK(s.medium.density.h_min == -1);
  CHECK(s.medium.density.h_max == 2);
  // The recorded scene re-loads from another folder (absolute OBJ path).
  const std::string elsewhere = (std::filesystem::path(BS_BINARY_DIR) / "test_tmp" / "moved-scene.json").string();
  std::filesystem::create_directories(std::filesystem::path(elsewhere).parent_path());
  std::ofstream(elsewhere) << e.dump();
  const Scene moved = load_scene(elsewhere);
  std::filesystem::remove(elsewhere);
  CHECK(moved.effective == e);
  CHECK(moved.shapes.size() == 2);
}

TEST_CASE("scene: width definitions map to B as documented", "[scene]") {
  auto phase_B = [](const std::string& def, double w) {
    json j = test::example_scene();
    j["phase"] = {{"type", "gaussian"}, {"width_deg", w}, {"width_definition", def}};
    return parse_scene(j, "w.json", ".").phase;
  };
  const double w = 12.0, wr = w * kPi / 180;
  // hwhm: the lobe falls to half at w; fwhm: at w/2.
  auto hw = phase_B("hwhm", w);
  CHECK(hw->eval_theta(wr) / hw->eval_theta(0) == Approx(0.5).epsilon(1e-12));
  auto fw = phase_B("fwhm", w);
  CHECK(fw->eval_theta(wr / 2) / fw->eval_theta(0) == Approx(0.5).epsilon(1e-12));
  // rms: sqrt(4B) = w, the small-angle rms angle; sigma: per-axis variance 2B = w^2.
  CHECK(std::sqrt(4 * phase_B("rms", w)->equivalent_B()) == Approx(wr).epsilon(1e-12));
  CHECK(2 * phase_B("sigma", w)->equivalent_B() == Approx(wr * wr).epsilon(1e-12));
  CHECK(std::sqrt(phase_B("rms", 0.5)->mean_theta2()) == Approx(0.5 * kPi / 180).epsilon(1e-4));
  // The same definitions for beams.
  json j = test::example_scene();
  j["beams"][0].erase("B_l");
  j["beams"][0]["width_deg"] = w;
  j["beams"][0]["width_definition"] = "hwhm";
  const Scene s = parse_scene(j, "b.json", ".");
  CHECK(s.beams[0].lobe()->eval_theta(wr) / s.beams[0].lobe()->eval_theta(0) == Approx(0.5).epsilon(1e-12));
}

TEST_CASE("scene: --set overrides", "[scene]") {
  CHECK(load_scene(kExample, {"medium.albedo=0.8"}).medium.sigma_s == Approx(0.8));
  CHECK(load_scene(kExample, {"phase={\"type\": \"isotropic\"}"}).phase->name() == "isotropic");
  const Scene hg = load_scene(kExample, {"phase={\"type\":\"henyey_greenstein\",\"g\":0.5}"});
  CHECK(hg.phase->mean_cosine() == 0.5);
  CHECK(load_scene(kExample, {"beams.0.B_l=0"}).beams[0].is_delta());
  CHECK(load_scene(kExample, {"camera.width=32", "camera.height=24"}).camera->height() == 24);
  CHECK(load_scene(kExample, {"name=a bare string"}).effective["name"] == "a bare string");
  CHECK(load_scene(kExample, {"psi.nz=10"}).psi.nz == 10);
  CHECK(load_scene(kExample, {"narrowbeam.steps=64"}).narrowbeam.steps == 64);
  CHECK(load_scene(kExample, {"beams.0.direction=[0,1,0]"}).beams[0].direction().y == 1.0);
  // Later overrides win.
  CHECK(load_scene(kExample, {"medium.albedo=0.8", "medium.albedo=0.6"}).medium.sigma_s == Approx(0.6));
  // A new block can be created by an override.
  CHECK(load_scene(kExample, {"medium.slab.z0=-1", "medium.slab.z1=1"}).medium.density.h_max == 1.0);
}

TEST_CASE("scene: --set on a medium coefficient keeps its partner fixed", "[scene]") {
  test::TempDir dir("form");
  // sigma_t/albedo form (the example: sigma_t 1, albedo 0.95).
  {
    const Scene s = load_scene(kExample, {"medium.sigma_s=0.5"});  // sigma_a stays 0.05
    CHECK(s.medium.sigma_s == Approx(0.5));
    CHECK(s.medium.sigma_a == Approx(0.05));
    CHECK(s.medium.sigma_t == Approx(0.55));
    CHECK(s.effective["medium"].contains("sigma_a"));
    CHECK_FALSE(s.effective["medium"].contains("albedo"));
  }
  {
    const Scene s = load_scene(kExample, {"medium.sigma_a=0.2"});  // sigma_s stays 0.95
    CHECK(s.medium.sigma_s == Approx(0.95));
    CHECK(s.medium.sigma_t == Approx(1.15));
  }
  {
    const Scene s = load_scene(kExample, {"medium.sigma_t=2"});  // albedo stays 0.95
    CHECK(s.medium.sigma_s == Approx(1.9));
  }
  // sigma_s/sigma_a form.
  json j = test::example_scene();
  j["medium"] = {{"sigma_s", 0.5}, {"sigma_a", 0.5}};
  const std::string f = dir.write("sa.json", j.dump());
  {
    const Scene s = load_scene(f, {"medium.albedo=0.9"});  // sigma_t stays 1
    CHECK(s.medium.sigma_t == Approx(1.0));
    CHECK(s.medium.sigma_s == Approx(0.9));
  }
  {
    const Scene s = load_scene(f, {"medium.sigma_t=3"});  // albedo stays 0.5
    CHECK(s.medium.sigma_s == Approx(1.5));
    CHECK(s.medium.sigma_a == Approx(1.5));
  }
  CHECK(load_scene(f, {"medium.sigma_s=0.7"}).medium.sigma_a == 0.5);
  // A chain: sigma_s (-> s/a form, sigma_a 0.05), then albedo (-> t/a form, sigma_t 0.55).
  const Scene c = load_scene(kExample, {"medium.sigma_s=0.5", "medium.albedo=0.5"});
  CHECK(c.medium.sigma_t == Approx(0.55));
  CHECK(c.medium.sigma_s == Approx(0.275));
  // Overriding a nested medium field does not change the form.
  CHECK(medium_of(kExample, {"medium.density.rho=2"}).contains("albedo"));
}

TEST_CASE("scene: every class of bad input names the file and the field", "[scene]") {
  test::TempDir dir("bad");
  const auto cases = test::bad_scenes();
  CHECK(cases.size() > 60);
  int n = 0;
  for (const auto& c : cases) {
    const std::string f = dir.write(fmt::format("bad{:02d}.json", n++), c.text);
    INFO(c.label);
    std::string msg;
    try {
      (void)load_scene(f, c.sets);
    } catch (const InputError& e) {
      msg = e.what();
    }
    INFO("message: " << msg);
    REQUIRE_FALSE(msg.empty());
    CHECK(msg.rfind(f + ": ", 0) == 0);
    if (c.field.empty()) CHECK(msg.find("not valid JSON") != std::string::npos);
    else CHECK(msg.find(c.field) != std::string::npos);
    CHECK(msg.find('\n') == std::string::npos);
  }
  // A missing file and a folder given as the scene.
  for (const std::string& f : {dir.file("absent.json"), dir.path().string()}) {
    try {
      (void)load_scene(f);
      FAIL("no error for " << f);
    } catch (const InputError& e) {
      CHECK(std::string(e.what()).rfind(f + ": ", 0) == 0);
    }
  }
}

TEST_CASE("scene: InputError messages stay on one line", "[scene]") {
  const InputError e(std::string("a\nb\tc\x7f"));
  CHECK(std::string(e.what()) == "a\\x0ab\\x09c\\x7f");
  CHECK(std::string(InputError("plain").what()) == "plain");
}
