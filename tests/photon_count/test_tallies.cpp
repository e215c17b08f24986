// --tally (photon_count.h Tallies): a run that scores only some tallies gives
// those bit for bit as the full run does (same seed; the walk draws the same
// numbers), for any thread count and across a resume; what it left out is
// absent from the output, and the readers of photon_output.h refuse it with
// the name of the missing tally; bad lists are refused (exit 2 from the tool).
#include <catch2/catch.hpp>
#include <filesystem>

#include "core/util/error.h"
#include "core/util/fileio.h"
#include "core/util/image.h"
#include "pc_test_util.h"
#include "photon_count/photon_count.h"
#include "photon_count/photon_output.h"
#include "photon_count/resume_state.h"

using namespace bs;
using namespace bs::pc;
using nlohmann::json;

namespace {

json scene_json() {
  // A tilted Gaussian beam into a slab: every order and the direct light land on the grid.
  return {{"medium", {{"sigma_t", 1.0}, {"albedo", 0.9}, {"slab", {{"z0", 0.0}, {"z1", 4.0}}}}},
          {"phase", {{"type", "henyey_greenstein"}, {"g", 0.7}}},
          {"beams", json::array({{{"position", {0, 0, 0}}, {"direction", {0, 0, 1}}, {"B_l", 0.02}, {"power", 2}}})},
          {"psi", {{"z_max", 4}, {"nz", 9}, {"r_max", 1.5}, {"nr", 7}}}};
}

PhotonCountSettings settings(const std::string& tally, int threads = 2) {
  PhotonCountSettings s;
  s.photons = 6000;
  s.batch_photons = 500;
  s.seed = 17;
  s.threads = threads;
  s.cosine_at = {1.0};
  s.tallies = Tallies::parse(tally);
  return s;
}

void same(const Tally& a, const Tally& b) {
  CHECK(a.mean == b.mean);
  CHECK(a.se == b.se);
}

// What `r` tallied equals the full run's; what it did not is empty.
void check_against_full(const PhotonCountResult& r, const PhotonCountResult& full) {
  const Tallies& t = r.tallies;
  REQUIRE(r.photons == full.photons);
  CHECK(r.batches == full.batches);
  CHECK(r.totals_mean == full.totals_mean);
  CHECK(r.totals_se == full.totals_se);
  same(r.mean_cosine, full.mean_cosine);
  if (t.psi) same(r.psi, full.psi);
  else CHECK(r.psi.mean.empty());
  for (int o = 1; o < 5; ++o) {
    if (t.orders) same(r.order[o], full.order[o]);
    else CHECK(r.order[o].mean.empty());
  }
  if (t.direct) same(r.order[0], full.order[0]);
  else CHECK(r.order[0].mean.empty());
  if (t.moments) {
    for (const auto& [a, b] : {std::pair{&r.M0, &full.M0}, {&r.M2, &full.M2}, {&r.r2, &full.r2},
                               {&r.M0_in, &full.M0_in}, {&r.M2_in, &full.M2_in}, {&r.r2_in, &full.r2_in}})
      same(*a, *b);
    for (int o = 0; o < 5; ++o) same(r.M0_order[o], full.M0_order[o]), same(r.M2_order[o], full.M2_order[o]);
  } else {
    CHECK(r.M0.mean.empty());
    CHECK(r.r2_in.mean.empty());
    CHECK(r.M2_order[0].mean.empty());
  }
}

}  // namespace

TEST_CASE("tally lists: names, order, all, and refusals", "[photon_count][tally]") {
  CHECK(Tallies{}.names() == "psi,orders,direct,moments");
  CHECK(Tallies::parse("all") == Tallies{});
  CHECK(Tallies::parse("moments,psi").names() == "psi,moments");  // canonical order, whatever the list's
  CHECK(Tallies::parse("orders").names() == "orders");
  CHECK(Tallies::parse("direct,direct").names() == "direct");
  for (const char* bad : {"", "psi,", ",psi", "psi,bogus", "Psi", "psi moments", "none"})
    CHECK_THROWS_AS(Tallies::parse(bad), InputError);
  CHECK_THROWS_WITH(Tallies::parse("psi,order"), Catch::Contains("'order'") && Catch::Contains("psi, orders"));
  PhotonCountSettings s = settings("moments");
  s.rel_error = 0.1;  // the stop rule reads psi
  CHECK_THROWS_WITH(validate(pct::scene_from(scene_json()), s), Catch::Contains("psi"));
}

TEST_CASE("a reduced tally equals the full run's channels bit for bit, for 1 and 2 threads",
          "[photon_count][tally]") {
  const Scene sc = pct::scene_from(scene_json());
  const PhotonCountResult full = count_photons(sc, settings("all"));
  REQUIRE(full.psi.mean.size() == 63);
  for (const char* tally : {"psi", "orders", "direct", "moments", "psi,moments", "orders,direct"}) {
    for (int threads : {1, 2}) {
      INFO("--tally " << tally << ", " << threads << " threads");
      check_against_full(count_photons(sc, settings(tally, threads)), full);
    }
  }
}

TEST_CASE("a reduced output holds only its tallies, and the readers refuse the rest by name",
          "[photon_count][tally]") {
  const Scene sc = pct::scene_from(scene_json());
  const Image full = to_image(count_photons(sc, settings("all")));
  const Image psi = to_image(count_photons(sc, settings("psi")));
  CHECK(full.meta.at("tallies") == "psi,orders,direct,moments");
  CHECK(psi.meta.at("tallies") == "psi");
  CHECK(output_channel(psi, "psi") == output_channel(full, "psi"));
  CHECK(output_channel(psi, "psi.var") == output_channel(full, "psi.var"));
  CHECK(output_moments(full)["M0"].size() == 10);
  for (const char* c : {"order1", "order4plus.var", "direct", "direct.var"}) {
    INFO(c);
    CHECK(psi.channel_index(c) < 0);
    CHECK(output_channel(full, c).size() == 63);
  }
  CHECK(psi.meta.count("moments") == 0);
  CHECK_THROWS_WITH(output_channel(psi, "order2"), Catch::Contains("no channel 'order2'") &&
                                                       Catch::Contains("tallied only 'psi'") &&
                                                       Catch::Contains("--tally including orders"));
  CHECK_THROWS_WITH(output_channel(psi, "direct.var"), Catch::Contains("--tally including direct"));
  CHECK_THROWS_WITH(output_moments(psi), Catch::Contains("no plane moments") && Catch::Contains("moments"));
  CHECK_THROWS_AS(output_channel(full, "medium"), InputError);  // not a photon_count channel at all
  const Image mom = to_image(count_photons(sc, settings("moments")));
  CHECK_THROWS_WITH(output_channel(mom, "psi"), Catch::Contains("--tally including psi"));
  CHECK(output_moments(mom) == output_moments(full));
  // Outputs from before --tally have no "tallies" and hold everything.
  Image old = full;
  old.meta.erase("tallies");
  CHECK(output_tallies(old) == Tallies{});
  CHECK(output_channel(old, "order3") == output_channel(full, "order3"));
  old.meta["tallies"] = "psi,nonsense";
  CHECK_THROWS_WITH(output_tallies(old), Catch::Contains("meta 'tallies'"));
}

TEST_CASE("resume keeps the tallies: continued equals uninterrupted, another --tally is refused",
          "[photon_count][tally][resume]") {
  const Scene sc = pct::scene_from(scene_json());
  PhotonCountSettings part = settings("psi,moments");
  part.photons = 2500;
  const PhotonCountResult first = count_photons(sc, part);
  Image img = to_image(first);
  img.meta["method"] = "photon_count";
  img.meta["seed"] = std::to_string(part.seed);
  img.meta["scene"] = sc.effective.dump();
  add_resume_state(img, first, part);
  const PhotonCountSettings s = settings("psi,moments", 1);
  const PhotonCountState st = read_resume_state(img, sc, s);
  check_against_full(count_photons(sc, s, &st), count_photons(sc, settings("all")));
  CHECK_THROWS_WITH(read_resume_state(img, sc, settings("all")), Catch::Contains("tallied 'psi,moments'"));
  CHECK_THROWS_WITH(read_resume_state(img, sc, settings("psi")), Catch::Contains("--tally psi"));
}

TEST_CASE("photon_count --tally: files, metadata, and exit 2 for bad lists", "[photon_count][tally][cli]") {
  namespace fs = std::filesystem;
  const pct::ToolFolder tool = pct::tool_folder("photon_count_tally", scene_json());
  const fs::path& dir = tool.dir;
  const std::string out = tool.file("out.exr");
  const std::string base = tool.exe + " " + tool.scene + " --seed 5 --quiet --batch 500 ";
  const auto run = pct::run_shell;
  REQUIRE(run(base + "--photons 3000 --out " + out) == 0);
  REQUIRE(fs::exists(dir / "out.csv"));
  const Image full = read_exr(out);
  CHECK(json::parse(read_text_file((dir / "out.json").string()))["tallies"] == "psi,orders,direct,moments");
  // --tally psi: only psi, no moments anywhere, and the old CSV is gone.
  REQUIRE(run(base + "--photons 3000 --tally psi --threads 1 --out " + out) == 0);
  const Image psi = read_exr(out);
  CHECK(psi.meta.at("tallies") == "psi");
  CHECK(psi.channel("psi") == full.channel("psi"));
  CHECK(psi.channel("psi.var") == full.channel("psi.var"));
  CHECK(psi.channel_index("order1") < 0);
  CHECK(psi.channel_index("direct") < 0);
  CHECK(psi.meta.count("moments") == 0);
  CHECK_FALSE(fs::exists(dir / "out.csv"));
  const json j = json::parse(read_text_file((dir / "out.json").string()));
  CHECK(j["tallies"] == "psi");
  CHECK_FALSE(j.contains("moments"));
  CHECK(j["totals"]["launched"]["mean"].get<double>() == 2.0);  // totals are always there
  for (const char* bad : {"--tally bogus", "--tally psi,", "--tally ''", "--tally moments --rel-error 0.1"}) {
    INFO(bad);
    CHECK(run(base + "--photons 3000 " + bad + " --out " + (dir / "bad.exr").string() + " 2>/dev/null") == 2);
  }
  CHECK_FALSE(fs::exists(dir / "bad.exr"));
  // A resume asking for other tallies than the file's is refused before any
  // work; with the file's own it continues.
  CHECK(run(base + "--photons 6000 --resume " + out + " --out " + (dir / "bad.exr").string() + " 2>/dev/null") == 2);
  CHECK_FALSE(fs::exists(dir / "bad.exr"));
  CHECK(run(base + "--photons 6000 --tally psi --resume " + out + " --out " + (dir / "more.exr").string()) == 0);
  CHECK(read_exr((dir / "more.exr").string()).meta.at("samples") == "6000");
}
