// The regression suite against fakes: baselines pass when nothing changed,
// fail when an error grows beyond the noise or a reference drifts.
#include <catch2/catch.hpp>

#include <filesystem>

#include "compare/regress.h"
#include "core/util/error.h"
#include "core/util/fileio.h"
#include "fakes.h"

using namespace bs::cmp;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

struct Suite {
  std::string root, sweep, baselines, out;
  explicit Suite(const std::string& tag) {
    root = test::temp_dir(tag);
    sweep = root + "/regress.json";
    baselines = root + "/baselines/regress.json";
    out = root + "/out";
    fs::create_directories(root + "/baselines");
    json j = test::test_sweep();
    j["axes"] = json::parse(R"([{"field": "medium.albedo", "values": [0.5, 0.9]}])");
    bs::atomic_write_text(sweep, j.dump(2));
  }
  ~Suite() { fs::remove_all(root); }
  int run(const test::FakeSet& f, bool update) const {
    RegressOptions o{sweep, baselines, out, update, {}};
    o.exec.quiet = true;
    return run_regress(o, f.reg, "test");
  }
};

}  // namespace

TEST_CASE("regress: unchanged methods pass, a grown error and a drifted reference fail", "[compare][regress]") {
  const Suite s("regress");
  {
    auto f = test::make_fakes();
    CHECK_THROWS_AS(s.run(*f, false), bs::InputError);  // no baselines yet
    CHECK(s.run(*f, true) == 0);
    REQUIRE(fs::is_regular_file(s.baselines));
    const json b = json::parse(bs::read_text_file(s.baselines));
    CHECK(b.at("rows").size() == 20);
    CHECK(b.at("references").size() == 4);
    for (const auto& r : b.at("references"))
      CHECK(fs::is_regular_file(fs::path(s.root) / "baselines" / r.at("file").get<std::string>()));
  }
  {
    auto f = test::make_fakes();
    CHECK(s.run(*f, false) == 0);  // cold rerun of the same code: identical numbers
  }
  {
    // "good" got worse: its bias went from 1% to 50% (noise floor 1/16 on images).
    auto f = test::make_fakes(0, 0.5);
    CHECK(s.run(*f, false) == 1);
  }
  {
    // The reference gained a bias of 10%: per element 1.6 of the combined standard
    // errors on images (se 1/16 relative each), but the sum over 96 pixels moves
    // by ~11 of its standard errors.
    auto f = test::make_fakes(0, 0.01, 0.1);
    CHECK(s.run(*f, false) == 1);
  }
}

TEST_CASE("regress: the drift test accepts an independent realisation and refuses a shift", "[compare][regress]") {
  auto f = test::make_fakes();
  const bs::Scene scene = bs::parse_scene(test::small_scene(), "t", ".");
  const auto& ref = *f->m.at("image/pathtracer");
  bs::RunSettings st;
  st.samples = 256;
  st.seed = 1;
  const bs::Image a = ref.run(scene, st).out;
  st.seed = 5;
  const bs::Image b = ref.run(scene, st).out;
  const DriftTest same = drift_test(a, a, OutputKind::Image);
  CHECK(same.pass);
  CHECK(same.worst_z == 0);
  const DriftTest indep = drift_test(b, a, OutputKind::Image);
  CHECK(indep.pass);
  CHECK(indep.tested == 96);
  bs::Image shifted = a;
  shifted.data[0][17] += 8 * std::sqrt(shifted.data[1][17]);  // one pixel 8 se off
  CHECK_FALSE(drift_test(shifted, a, OutputKind::Image).pass);
}
