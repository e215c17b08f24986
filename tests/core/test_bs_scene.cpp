// The bs_scene tool as a user runs it: valid scenes print the effective scene
// and derived values (exit 0); every bad input gives exit 2 and exactly one
// line on stderr naming the file and the field.
#include <sys/wait.h>

#include <catch2/catch.hpp>
#include <fmt/format.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "bad_scenes.h"
#include "core/scene/scene.h"
#include "tmpdir.h"

using bs::test::listing;
using bs::test::slurp;

namespace {

const std::string kTool = std::string(BS_BINARY_DIR) + "/core/bs_scene";
const std::string kExample = std::string(BS_SOURCE_DIR) + "/scenes/paper_like.json";

std::string quote(const std::string& s) {
  std::string q(1, '\'');
  for (char c : s) {
    if (c == '\'') q.append("'\\''");
    else q.push_back(c);
  }
  q.push_back('\'');
  return q;
}

struct Run {
  int code = -1;
  std::string out, err;
};

Run run(const bs::test::TempDir& dir, const std::vector<std::string>& args) {
  // Appends only: GCC 12 warns falsely (-Wrestrict) on "literal" + std::string.
  std::string cmd = quote(kTool);
  for (const auto& a : args) cmd.append(" ").append(quote(a));
  cmd.append(" >").append(quote(dir.file("stdout"))).append(" 2>").append(quote(dir.file("stderr")));
  const int st = std::system(cmd.c_str());
  Run r;
  r.code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  r.out = slurp(dir.file("stdout"));
  r.err = slurp(dir.file("stderr"));
  return r;
}

bool one_line(const std::string& s) { return !s.empty() && s.back() == '\n' && s.find('\n') == s.size() - 1; }

}  // namespace

TEST_CASE("bs_scene prints the effective scene and derived values", "[tool]") {
  REQUIRE(std::filesystem::exists(kTool));
  bs::test::TempDir dir("tool-ok");
  const Run r = run(dir, {kExample, "--set", "medium.albedo=0.8", "--set", "beams.0.B_l=0"});
  INFO(r.err);
  REQUIRE(r.code == 0);
  CHECK(r.err.empty());
  const auto j = nlohmann::json::parse(r.out);
  CHECK(j["scene"] == bs::load_scene(kExample, {"medium.albedo=0.8", "beams.0.B_l=0"}).effective);
  CHECK(j["derived"]["sigma_s"].get<double>() == Approx(0.8));
  CHECK(j["derived"]["beams"][0]["pencil"] == true);
  CHECK(j["derived"]["psi"]["dz"].get<double>() == Approx(0.1));
  // --scene-only prints a scene file that loads to the same effective scene.
  const Run s = run(dir, {kExample, "--set", "phase.B=0.01", "--scene-only"});
  REQUIRE(s.code == 0);
  const std::string f = dir.write("eff.json", s.out);
  CHECK(bs::load_scene(f).effective == bs::load_scene(kExample, {"phase.B=0.01"}).effective);
  CHECK(run(dir, {"--help"}).code == 0);
}

TEST_CASE("bs_scene: bad input gives exit 2 and one line naming the file and field", "[tool]") {
  REQUIRE(std::filesystem::exists(kTool));
  bs::test::TempDir dir("tool-bad");
  int n = 0;
  for (const auto& c : bs::test::bad_scenes()) {
    const std::string f = dir.write(fmt::format("bad{:02d}.json", n++), c.text);
    std::vector<std::string> args = {f};
    for (const auto& s : c.sets) args.insert(args.end(), {"--set", s});
    const Run r = run(dir, args);
    INFO(c.label << "\nstderr: " << r.err);
    CHECK(r.code == 2);
    CHECK(r.out.empty());
    CHECK(one_line(r.err));
    CHECK(r.err.rfind("bs_scene: error: " + f + ": ", 0) == 0);
    CHECK(r.err.find(c.field.empty() ? "not valid JSON" : c.field) != std::string::npos);
  }
  // Command-line misuse: also one line and exit 2.
  for (const auto& args : std::vector<std::vector<std::string>>{
           {}, {kExample, "--bogus"}, {kExample, "--set"}, {dir.file("absent.json")}}) {
    const Run r = run(dir, args);
    INFO("args: " << args.size() << " stderr: " << r.err);
    CHECK(r.code == 2);
    CHECK(one_line(r.err));
  }
}
