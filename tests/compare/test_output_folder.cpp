// One writer per output folder, no stale temporaries, no configurations of
// another sweep (issue: two sweeps into one --out mixed their files).
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>

#include "compare/collect.h"
#include "compare/executor.h"
#include "compare/output_folder.h"
#include "core/util/error.h"
#include "fakes.h"

using namespace bs::cmp;
using nlohmann::json;
namespace fs = std::filesystem;

TEST_CASE("output folder: a second writer is refused at once, and the lock goes with its holder", "[compare][outdir]") {
  const std::string dir = test::temp_dir("outdir-lock");
  {
    const OutputFolder a(dir);
    // flock belongs to the open file: a second open in this process conflicts like another process's.
    CHECK_THROWS_WITH(OutputFolder(dir), Catch::Contains("being written by another compare"));
  }
  CHECK_NOTHROW(OutputFolder(dir));
  // A lock file that is a link is not followed.
  fs::remove(fs::path(dir) / ".compare.lock");
  fs::create_symlink("/etc/passwd", fs::path(dir) / ".compare.lock");
  CHECK_THROWS_AS(OutputFolder(dir), bs::InputError);
  fs::remove_all(dir);
}

TEST_CASE("output folder: temporaries a killed run left are removed, nothing else", "[compare][outdir]") {
  const std::string dir = test::temp_dir("outdir-tmp");
  fs::create_directories(fs::path(dir) / "configs" / "c00-0123abcd");
  const std::vector<std::string> stale = {"results.tmp-4242-0123456789abcdef.json",
                                          "configs/c00-0123abcd/image_reference.tmp-17-fedcba9876543210.exr"};
  const std::vector<std::string> kept = {"results.json", "notes.tmp-x.txt", "configs/c00-0123abcd/image_single_8.exr"};
  for (const auto& f : stale) std::ofstream(fs::path(dir) / f) << "x";
  for (const auto& f : kept) std::ofstream(fs::path(dir) / f) << "x";
  const OutputFolder o(dir);
  CHECK(o.stale_temporaries_removed() == 2);
  for (const auto& f : stale) CHECK_FALSE(fs::exists(fs::path(dir) / f));
  for (const auto& f : kept) CHECK(fs::exists(fs::path(dir) / f));
  CHECK(is_temporary_name("a.tmp-1-0000000000000000.exr"));
  CHECK_FALSE(is_temporary_name("a.tmp-1-000000000000000.exr"));
  fs::remove_all(dir);
}

TEST_CASE("output folder: collecting another sweep into it leaves only that sweep's configurations", "[compare][outdir]") {
  const std::string cache = test::temp_dir("outdir-cache"), out = test::temp_dir("outdir-out");
  auto f = test::make_fakes();
  ExecOptions q;
  q.quiet = true;
  json a = test::test_sweep();
  json b = a;
  b["name"] = "other";
  b["axes"] = json::parse(R"([{"field": "medium.albedo", "values": [0.7]}])");
  const Sweep sa = parse_sweep(a, "a.json", ".", f->reg), sb = parse_sweep(b, "b.json", ".", f->reg);
  const SweepRun ra = run_sweep(sa, f->reg, Cache(cache), q), rb = run_sweep(sb, f->reg, Cache(cache), q);
  collect(ra.plan, Cache(cache), out, json::object(), false);
  REQUIRE(test::listing_dirs(out + "/configs").size() == 4);
  const CollectReport cr = collect(rb.plan, Cache(cache), out, json::object(), false);
  CHECK(cr.removed_configs == 4);
  const auto left = test::listing_dirs(out + "/configs");
  REQUIRE(left.size() == 1);
  CHECK(left[0] == rb.plan.configs[0].id);
  fs::remove_all(cache);
  fs::remove_all(out);
}
