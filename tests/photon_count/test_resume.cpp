// --resume: a run continued from the state of a shorter or interrupted run
// equals one uninterrupted run over the same photons bit for bit, for any
// thread count, also through the EXR file; a state from another scene, seed,
// option set or batch size is refused with an InputError.
#include <catch2/catch.hpp>
#include <filesystem>

#include "core/util/error.h"
#include "core/util/fileio.h"
#include "core/util/image.h"
#include "core/util/interrupt.h"
#include "pc_test_util.h"
#include "photon_count/photon_count.h"
#include "photon_count/photon_output.h"
#include "photon_count/resume_state.h"

using namespace bs;
using namespace bs::pc;

namespace {

Scene test_scene(double albedo = 0.95) {
  return pct::scene_from({{"medium", {{"sigma_t", 1.0}, {"albedo", albedo}, {"slab", {{"z0", 0.0}, {"z1", 5.0}}}}},
                          {"phase", {{"type", "henyey_greenstein"}, {"g", 0.8}}},
                          {"beams", nlohmann::json::array({{{"position", {0, 0, 0}}, {"direction", {0, 0, 1}},
                                                            {"B_l", 0.01}, {"power", 1}}})},
                          {"psi", {{"z_max", 5}, {"nz", 12}, {"r_max", 2}, {"nr", 10}}}});
}

PhotonCountSettings settings() {
  PhotonCountSettings s;
  s.photons = 24000;
  s.batch_photons = 1000;
  s.seed = 41;
  s.cosine_at = {0.5, 2.0};
  return s;
}

// Every number of the result, and the state itself, must agree exactly.
void require_identical(const PhotonCountResult& a, const PhotonCountResult& b) {
  REQUIRE(a.photons == b.photons);
  CHECK(a.batches == b.batches);
  CHECK(a.psi.mean == b.psi.mean);
  CHECK(a.psi.se == b.psi.se);
  for (int o = 0; o < 5; ++o) {
    CHECK(a.order[o].mean == b.order[o].mean);
    CHECK(a.order[o].se == b.order[o].se);
    CHECK(a.M0_order[o].mean == b.M0_order[o].mean);
    CHECK(a.M2_order[o].se == b.M2_order[o].se);
  }
  CHECK(a.M0.mean == b.M0.mean);
  CHECK(a.M2.se == b.M2.se);
  CHECK(a.r2.mean == b.r2.mean);
  CHECK(a.r2.se == b.r2.se);
  CHECK(a.r2_in.se == b.r2_in.se);
  CHECK(a.totals_mean == b.totals_mean);
  CHECK(a.totals_se == b.totals_se);
  CHECK(a.mean_cosine.mean == b.mean_cosine.mean);
  CHECK(a.mean_cosine.se == b.mean_cosine.se);
  CHECK(a.state.next_photon == b.state.next_photon);
  CHECK(a.state.values == b.state.values);
}

// The output image with the meta the tool gives it (main.cpp). insert_or_assign
// with std::string values: GCC 12 warns falsely (-Wrestrict, bug 105329) on
// assigning string literals into map entries at -O3.
Image tool_image(const PhotonCountResult& r, const Scene& sc, const PhotonCountSettings& s) {
  Image img = to_image(r);
  img.meta.insert_or_assign("method", std::string("photon_count"));
  img.meta.insert_or_assign("seed", std::to_string(s.seed));
  img.meta.insert_or_assign("scene", sc.effective.dump());
  add_resume_state(img, r, s);
  return img;
}

// The state as the tool writes and reads it: image channels through an EXR file.
PhotonCountState through_exr(const PhotonCountResult& r, const Scene& sc, const PhotonCountSettings& s,
                             const std::string& name) {
  const Image img = tool_image(r, sc, s);
  const std::filesystem::path dir = std::filesystem::path(BS_BINARY_DIR) / "test_tmp" / "photon_count_resume";
  std::filesystem::create_directories(dir);
  const std::string path = (dir / name).string();
  write_exr(path, img);
  return read_resume_state(read_exr(path), sc, s);
}

}  // namespace

TEST_CASE("resume from a shorter run equals one uninterrupted run, bit for bit", "[photon_count][resume]") {
  const Scene sc = test_scene();
  PhotonCountSettings s = settings();
  s.threads = 2;
  const PhotonCountResult full = count_photons(sc, s);
  REQUIRE(full.photons == 24000);

  PhotonCountSettings part = s;
  part.photons = 9000;  // nine whole batches
  part.threads = 1;
  const PhotonCountResult first = count_photons(sc, part);
  REQUIRE(first.state.next_photon == 9000);
  CHECK(first.psi.mean != full.psi.mean);

  SECTION("from the state in memory, on one thread") {
    PhotonCountSettings rest = s;
    rest.threads = 1;
    require_identical(count_photons(sc, rest, &first.state), full);
  }
  SECTION("through the EXR file, on two threads, in two more steps") {
    const PhotonCountState st = through_exr(first, sc, part, "first.exr");
    CHECK(st.values == first.state.values);
    PhotonCountSettings mid = s;
    mid.photons = 17000;
    const PhotonCountResult second = count_photons(sc, mid, &st);
    require_identical(count_photons(sc, s, &second.state), full);
  }
}

TEST_CASE("resume from an interrupted run equals one uninterrupted run", "[photon_count][resume][interrupt]") {
  const Scene sc = test_scene();
  PhotonCountSettings s = settings();
  s.photons = 400000;
  s.batch_photons = 2000;
  s.cosine_at = {};
  const PhotonCountResult cut = pct::count_interrupted(sc, s, 60);
  REQUIRE(cut.interrupted);
  REQUIRE(cut.photons < s.photons);
  CHECK(cut.photons % s.batch_photons == 0);  // whole batches only
  CHECK(cut.state.next_photon == cut.photons);
  if (cut.photons > 0) CHECK(std::abs(cut.energy_balance()) < 1e-12);
  const PhotonCountState st = through_exr(cut, sc, s, "cut.exr");
  const PhotonCountResult resumed = count_photons(sc, s, &st);
  CHECK_FALSE(resumed.interrupted);
  require_identical(resumed, count_photons(sc, s));
}

TEST_CASE("a resume file of another scene, seed, option set or batch size is refused", "[photon_count][resume][input]") {
  const Scene sc = test_scene();
  PhotonCountSettings s = settings();
  s.photons = 3000;
  const PhotonCountResult r = count_photons(sc, s);
  REQUIRE_NOTHROW(through_exr(r, sc, s, "ok.exr"));

  const Image img = tool_image(r, sc, s);
  CHECK_NOTHROW(read_resume_state(img, sc, s));
  CHECK_THROWS_AS(read_resume_state(img, test_scene(0.9), s), InputError);  // another scene
  PhotonCountSettings other = s;
  other.seed = 42;
  CHECK_THROWS_AS(read_resume_state(img, sc, other), InputError);
  other = s;
  other.absorption = Absorption::Analog;
  CHECK_THROWS_AS(read_resume_state(img, sc, other), InputError);
  other = s;
  other.cosine_at = {0.5};
  CHECK_THROWS_AS(read_resume_state(img, sc, other), InputError);
  Image old = img;
  old.meta.insert_or_assign("pc.version", std::string("1"));  // another estimator version (random stream)
  CHECK_THROWS_AS(read_resume_state(old, sc, s), InputError);
  Image path_tracer = img;
  path_tracer.meta.insert_or_assign("method", std::string("pathtracer"));
  CHECK_THROWS_AS(read_resume_state(path_tracer, sc, s), InputError);
  Image corrupt = img;
  corrupt.data[static_cast<size_t>(corrupt.channel_index("pc.state.0.1"))][3] = 0.5f;
  CHECK_THROWS_AS(read_resume_state(corrupt, sc, s), InputError);

  // A state that does not fit this run is refused by count_photons, before any work.
  other = s;
  other.batch_photons = 500;
  CHECK_THROWS_AS(count_photons(sc, other, &r.state), InputError);
  PhotonCountState short_state = r.state;
  short_state.values.pop_back();
  CHECK_THROWS_AS(count_photons(sc, s, &short_state), InputError);
}

TEST_CASE("photon_count tool: --resume continues a file to the uninterrupted result; a mismatch exits 2",
          "[photon_count][resume][cli]") {
  namespace fs = std::filesystem;
  const pct::ToolFolder tool =
      pct::tool_folder("photon_count_resume_cli", {{"medium", {{"sigma_t", 1.0}, {"albedo", 0.9}}},
                                                   {"phase", {{"type", "henyey_greenstein"}, {"g", 0.6}}},
                                                   {"beams", pct::pencil_beam()},
                                                   {"psi", {{"z_max", 4}, {"nz", 8}, {"r_max", 1}, {"nr", 5}}}});
  auto run = [&](const std::string& args) {
    return pct::run_shell(tool.exe + " " + tool.scene + " --batch 500 --quiet " + args + " 2>/dev/null");
  };
  const std::string d = tool.dir.string() + "/";
  REQUIRE(run("--seed 4 --photons 3000 --threads 1 --out " + d + "part.exr") == 0);
  REQUIRE(run("--seed 4 --photons 7000 --threads 2 --resume " + d + "part.exr --out " + d + "resumed.exr") == 0);
  REQUIRE(run("--seed 4 --photons 7000 --threads 1 --out " + d + "full.exr") == 0);
  CHECK(read_exr(d + "resumed.exr").meta.at("samples") == "7000");
  CHECK(read_text_file(d + "resumed.csv") == read_text_file(d + "full.csv"));
  const Image a = read_exr(d + "resumed.exr"), b = read_exr(d + "full.exr");
  CHECK(a.channel("psi") == b.channel("psi"));
  CHECK(a.channel("psi.var") == b.channel("psi.var"));
  CHECK(a.meta.at("totals") == b.meta.at("totals"));
  CHECK(run("--seed 4 --photons 7000 --set medium.albedo=0.8 --resume " + d + "part.exr --out " + d + "x.exr") == 2);
  CHECK(run("--photons 7000 --seed 5 --resume " + d + "part.exr --out " + d + "x.exr") == 2);
  CHECK_FALSE(fs::exists(d + "x.exr"));
}
