// The Method interface and the command-line tool: channel names, metadata and
// the files beside the EXR (the contract with compare and narrowbeam).
#include <catch2/catch.hpp>
#include <fstream>

#include "core/util/fileio.h"
#include "core/util/image.h"
#include "pc_test_util.h"
#include "photon_count/photon_count_method.h"

using namespace bs;
using nlohmann::json;

namespace {

json scene_json() {
  return {{"medium", {{"sigma_t", 1.0}, {"albedo", 0.9}}},
          {"phase", {{"type", "gaussian"}, {"B", 0.05}}},
          {"beams", pc::pct::pencil_beam()},
          {"psi", {{"z_max", 4}, {"nz", 10}, {"r_max", 1}, {"nr", 6}}}};
}

const std::vector<std::string> kChannels = {"psi",    "psi.var",    "order1",     "order1.var",
                                            "order2", "order2.var", "order3",     "order3.var",
                                            "order4plus", "order4plus.var", "direct", "direct.var"};

}  // namespace

TEST_CASE("photon_count as a Method", "[photon_count][method]") {
  const auto m = pc::make_photon_count_method();
  CHECK(m->name() == "photon_count");
  CHECK(m->produces_psi());
  CHECK_FALSE(m->deterministic());
  const Scene sc = pc::pct::scene_from(scene_json());
  RunSettings rs;
  rs.samples = 3000;
  rs.quiet = true;
  const RunResult r = m->run(sc, rs);
  CHECK(r.samples_done == 3000);
  CHECK(r.out.width == 6);
  CHECK(r.out.height == 10);
  for (const auto& c : kChannels) CHECK(r.out.channel_index(c) >= 0);
  for (const char* k : {"scene", "derived", "seed", "tool", "method", "code_version", "wall_time_s", "preprocess_s",
                        "samples", "moments", "totals", "grid"})
    CHECK(r.out.meta.count(k) == 1);
  const json totals = json::parse(r.out.meta.at("totals"));
  CHECK(totals["launched"]["mean"].get<double>() == 1.0);
  CHECK(json::parse(r.out.meta.at("moments"))["M0"].size() == 11);
  CHECK(json::parse(r.out.meta.at("grid"))["nr"] == 6);
}

TEST_CASE("photon_count tool writes EXR, JSON and CSV; bad input exits 2", "[photon_count][cli]") {
  const pc::pct::ToolFolder tool = pc::pct::tool_folder("photon_count", scene_json());
  const std::string& exe = tool.exe;
  const std::string& scene = tool.scene;
  const std::string out = tool.file("out.exr");
  const auto run = pc::pct::run_shell;
  CHECK(run(exe + " " + scene + " --photons 4000 --seed 3 --threads 2 --quiet --set psi.nz=8 --out " + out) == 0);
  const Image img = read_exr(out);
  CHECK(img.width == 6);
  CHECK(img.height == 8);
  for (const auto& c : kChannels) CHECK(img.channel_index(c) >= 0);
  CHECK(img.meta.at("samples") == "4000");
  const json j = json::parse(read_text_file(tool.file("out.json")));
  CHECK(j["photons"] == 4000);
  CHECK(j["scene"]["psi"]["nz"] == 8);
  CHECK(j["moments"]["z"].size() == 9);
  CHECK(std::abs(j["totals"]["energy_balance_residual"].get<double>()) < 1e-12);
  std::ifstream csv(tool.file("out.csv"));
  int lines = 0;
  for (std::string l; std::getline(csv, l);) ++lines;
  CHECK(lines == 1 + 9);
  CHECK(run(exe + " " + scene + " --photons 10 --quiet --set medium.albedo=2 --out " + out + " 2>/dev/null") == 2);
  CHECK(run(exe + " " + tool.file("missing.json") + " --quiet --out " + out + " 2>/dev/null") == 2);
}
