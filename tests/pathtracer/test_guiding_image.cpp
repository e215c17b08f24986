// Guiding, the shared join subpaths and the roulette on connections change
// densities only: the guided walks (light: lguide, camera: cguide;
// guided_direction.h), the joins' and light tracing's shared pool
// (join_pool.h) and join_thinning.h must give the image of pt-2's estimator
// (one join subpath per camera path, no guiding, no roulette on
// connections) pixel by pixel within the two
// standard errors (z-test per pixel, Sidak-corrected over the pixels, fixed
// seeds). The scene is the one of test_agreement.cpp's whole-path MIS test
// (source and camera outside a slab, so that every technique has finite
// variance), with Russian roulette from the first event. Also: guided runs
// are bit-identical for 1 and 2 threads and through --resume, and a resume
// with other guide options is refused.
#include <catch2/catch.hpp>

#include "core/util/error.h"
#include "pt_test_util.h"
#include "support/stats.h"

using namespace bs;
using namespace bs::pt;
using nlohmann::json;

namespace {

using G = PathTracerOptions::Guiding;

PathTracerOptions options(const std::string& strategies, bool pool, G light, G camera, double thinning) {
  PathTracerOptions o;
  set_strategies(o, strategies);
  o.rr_depth = 1;
  o.join_pool = pool;
  o.join_thinning = thinning;
  o.guide_light = light;
  o.guide_camera = camera;
  o.guide_paths = 300;  // 14400 training paths: a few dozen cells
  return o;
}

void agree(const Image& a, const Image& b, const std::string& ch, const std::string& what) {
  const auto z = bs::test::z_test(ptt::chan(a, ch), ptt::se_of(a, ch), ptt::chan(b, ch), ptt::se_of(b, ch), 1e-3, 1e-20);
  INFO(what << " [" << ch << "]: " << z.message);
  CHECK(z.pass);
  CHECK(z.tested > 40);
}

// The guides were trained into more than one cell and used.
void check_guided(const Image& img, bool light, bool camera) {
  INFO(img.meta.at("pt.guided") << "; " << img.meta.at("pt.guide_cells"));
  CHECK(img.meta.at("pt.guided") ==
        std::string("light ") + (light ? "yes" : "no") + ", camera " + (camera ? "yes" : "no"));
  int lc = 0, lt = 0, cc = 0, ct = 0;
  std::sscanf(img.meta.at("pt.guide_cells").c_str(), "light %d of %d, camera %d of %d", &lc, &lt, &cc, &ct);
  if (light) CHECK(lc > 4);
  if (camera) CHECK(cc > 4);
}

}  // namespace

TEST_CASE("guided and pooled images agree with pt-2's estimator", "[pathtracer][guiding][agreement]") {
  const Scene sc = ptt::mis_slab_scene();
  const Image ref = ptt::render(sc, options("dist+eq+lt+join", false, G::Off, G::Off, 0), 3072, 31).out;
  struct Case {
    std::string name, strategies;
    bool pool;
    G light, camera;
    double thinning;
  };
  // eps 0.2: a far stronger roulette than the default (0.01), so that most connections go through it.
  for (const Case& c : {Case{"pool", "dist+eq+lt+join", true, G::Off, G::Off, 0},
                        Case{"roulette on connections", "dist+eq+lt+join", false, G::Off, G::Off, 0.2},
                        Case{"pool + roulette (auto)", "dist+eq+lt+join", true, G::Off, G::Off, 0.2},
                        Case{"pool + roulette + light guide", "dist+eq+lt+join", true, G::On, G::Off, 0.2},
                        Case{"light guide, own subpaths", "dist+eq+lt+join", false, G::On, G::Off, 0},
                        Case{"pool + camera guide", "dist+eq+lt+join", true, G::Off, G::On, 0},
                        Case{"pool + both guides + roulette", "dist+eq+lt+join", true, G::On, G::On, 0.2},
                        Case{"light tracing + light guide", "dist+eq+lt", true, G::On, G::Off, 0.2}}) {
    const Image img = ptt::render(sc, options(c.strategies, c.pool, c.light, c.camera, c.thinning), 1024, 32).out;
    check_guided(img, c.light == G::On, c.camera == G::On);
    for (const std::string ch : {"multiple", "total"}) agree(ref, img, ch, c.name);
  }
}

TEST_CASE("guided camera paths alone agree with unguided ones", "[pathtracer][guiding][agreement]") {
  // Camera paths without light subpaths: the guided throughput (phase / mixture
  // density) and the last-vertex strategies' balance on guided segments, alone.
  const Scene sc = ptt::mis_slab_scene();
  const Image plain = ptt::render(sc, options("dist+eq", false, G::Off, G::Off, 0), 4096, 41).out;
  const Image guided = ptt::render(sc, options("dist+eq", false, G::Off, G::On, 0), 4096, 42).out;
  check_guided(guided, false, true);
  for (const std::string ch : {"single", "multiple"}) agree(plain, guided, ch, "dist+eq vs dist+eq+cguide");
  // Trained from camera paths (options.h guide_camera_passes), with light
  // subpaths too: against the same techniques unguided (pt-2's estimator).
  // Not against the camera paths alone: their `multiple` is heavy-tailed in
  // a few pixels (one of them, low at seed 41 with its variance
  // underestimated, failed about half of the seeds of this image).
  PathTracerOptions cam = options("dist+eq+lt+join", true, G::Off, G::On, 0.01);
  cam.guide_camera_passes = 2;
  const Image ct = ptt::render(sc, cam, 2048, 43).out;
  // 48 pixels x 2 passes give fewer samples than one cell holds: one guided cell.
  CHECK(ct.meta.at("pt.guided") == "light no, camera yes");
  CHECK(ct.meta.at("pt.guide_cells").find("camera 1 of 1") != std::string::npos);
  const Image pt2 = ptt::render(sc, options("dist+eq+lt+join", false, G::Off, G::Off, 0), 3072, 44).out;
  for (const std::string ch : {"single", "multiple"}) agree(pt2, ct, ch, "pt-2's estimator vs camera-trained cguide");
}

TEST_CASE("guided runs: bit-identical for 1 and 2 threads and through resume", "[pathtracer][guiding][determinism]") {
  const Scene sc = ptt::mis_slab_scene();
  const PathTracerOptions o = options("full", true, G::On, G::On, 0.05);
  const RunResult a = ptt::render(sc, o, 24, 5, 1), b = ptt::render(sc, o, 24, 5, 2);
  REQUIRE(a.out.channels == b.out.channels);
  for (const auto& c : a.out.channels) CHECK(a.out.channel(c) == b.out.channel(c));
  CHECK(a.out.meta.at("pt.image_sum.total") == b.out.meta.at("pt.image_sum.total"));
  const RunResult part = ptt::render(sc, o, 10, 5);
  const std::string path = std::string(BS_BINARY_DIR) + "/pt_guided_resume_test.exr";
  write_exr(path, part.out);
  const Image back = read_exr(path);
  std::remove(path.c_str());
  const RunResult resumed = ptt::render(sc, o, 24, 5, 2, &back);
  for (const auto& c : a.out.channels) CHECK(a.out.channel(c) == resumed.out.channel(c));
  CHECK(a.out.meta.at("pt.image_sum.total") == resumed.out.meta.at("pt.image_sum.total"));
  // The guides are retrained from the seed on resume; other guide options
  // would give another estimator, so they are refused.
  PathTracerOptions other = o;
  other.guide_fraction = 0.3;
  CHECK_THROWS_AS(ptt::render(sc, other, 24, 5, 2, &back), InputError);
  other = o;
  other.join_pool = false;
  CHECK_THROWS_AS(ptt::render(sc, other, 24, 5, 2, &back), InputError);
  other = o;
  other.join_thinning = 0;
  CHECK_THROWS_AS(ptt::render(sc, other, 24, 5, 2, &back), InputError);
  // The camera guide trained from camera passes: the same for 1 and 2
  // threads and through resume, and another guide than the light-trained one.
  PathTracerOptions ct = o;
  ct.guide_camera_passes = 2;
  const RunResult c1 = ptt::render(sc, ct, 24, 5, 1), c2 = ptt::render(sc, ct, 24, 5, 2);
  CHECK(c1.out.channel("total") == c2.out.channel("total"));
  CHECK(c1.out.channel("total") != a.out.channel("total"));
  const RunResult cpart = ptt::render(sc, ct, 10, 5);
  const RunResult cres = ptt::render(sc, ct, 24, 5, 2, &cpart.out);
  CHECK(cres.out.channel("total") == c1.out.channel("total"));
  CHECK(cres.out.channel("total.var") == c1.out.channel("total.var"));
}
