// OBJ limits and reuse (issue 16 item 12, core/scene/obj_reader.h): a face of more
// than 1024 vertices and a file over 256 MiB are refused before parsing, with
// a message naming the file (and the line); a file listed as many shapes is
// read once per process, and read again once it changes; an OBJ path that is
// not a regular file is refused without blocking.
#include <fcntl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <fmt/format.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "core/util/error.h"
#include "core/scene/obj_reader.h"
#include "core/scene/scene.h"
#include "tmpdir.h"

using namespace bs;
namespace fs = std::filesystem;

namespace {

// A fan of n vertices on the unit circle as one face.
std::string polygon_obj(int n) {
  std::string s = "# one polygon\n";
  for (int i = 0; i < n; ++i) {
    const double a = 2 * kPi * i / n;
    s += fmt::format("v {} {} 0\n", std::cos(a), std::sin(a));
  }
  s += "f";
  for (int i = 1; i <= n; ++i) s += fmt::format(" {}", i);
  return s + "\n";
}

// A grid of (n+1)^2 vertices and 2 n^2 triangles.
std::string grid_obj(int n, double z) {
  std::string s;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) s += fmt::format("v {} {} {}\n", i * 0.01, j * 0.01, z);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const int a = j * (n + 1) + i + 1, b = a + 1, c = a + n + 1, d = c + 1;
      s += fmt::format("f {} {} {}\nf {} {} {}\n", a, b, d, a, d, c);
    }
  return s;
}

// Bytes this process has read through read(2) and friends so far.
long long bytes_read() {
  std::ifstream io("/proc/self/io");
  std::string key;
  long long v = 0;
  while (io >> key >> v)
    if (key == "rchar:") return v;
  return -1;
}

std::string scene_with_shapes(const std::string& obj, int copies) {
  nlohmann::json g = nlohmann::json::array();
  for (int i = 0; i < copies; ++i)
    g.push_back({{"type", "obj"}, {"file", obj}, {"translate", {0.0, 0.0, 0.1 * i}}});
  nlohmann::json s = {{"medium", {{"sigma_t", 1.0}, {"albedo", 0.5}}},
                      {"phase", {{"type", "isotropic"}}},
                      {"beams", {{{"position", {0, 0, -1}}, {"direction", {0, 0, 1}}, {"B_l", 0.01}}}},
                      {"geometry", g}};
  return s.dump();
}

}  // namespace

TEST_CASE("OBJ: a face over 1024 vertices is refused naming the file and the line", "[obj]") {
  test::TempDir dir("objface");
  const std::string ok = dir.write("ok.obj", polygon_obj(1024));
  CHECK(read_obj(ok).faces.size() == 1022);  // the largest face allowed, triangulated
  const std::string big = dir.write("big.obj", polygon_obj(1025));
  try {
    (void)read_obj(big);
    FAIL("a 1025-vertex face was accepted");
  } catch (const InputError& e) {
    const std::string m = e.what();
    INFO(m);
    CHECK(m.find(big) != std::string::npos);
    CHECK(m.find("line 1027") != std::string::npos);  // comment, 1025 vertices, then the face
    CHECK(m.find("1025") != std::string::npos);
  }
  // Through a scene: the refusal names the scene field too.
  const std::string scene = dir.write("scene.json", scene_with_shapes(big, 1));
  CHECK_THROWS_WITH(load_scene(scene), Catch::Contains("geometry.0.file") && Catch::Contains("line 1027"));
}

TEST_CASE("OBJ: a file over 256 MiB is refused before it is read", "[obj]") {
  test::TempDir dir("objhuge");
  const std::string f = dir.file("huge.obj");
  {
    std::ofstream(f) << "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
  }
  REQUIRE(::truncate(f.c_str(), (256LL << 20) + 1) == 0);  // sparse: no disk used
  const long long before = bytes_read();
  CHECK_THROWS_WITH(read_obj(f), Catch::Contains(f) && Catch::Contains("256 MiB"));
  CHECK(bytes_read() - before < (1 << 20));
}

TEST_CASE("OBJ: one file listed as many shapes is read once, and again once it changes", "[obj]") {
  test::TempDir dir("objonce");
  const std::string obj = dir.write("grid.obj", grid_obj(150, 0.0));  // ~ 1.5 MB
  const long long size = static_cast<long long>(fs::file_size(obj));
  REQUIRE(size > 500000);
  const std::string scene = dir.write("scene.json", scene_with_shapes(obj, 20));
  const long long before = bytes_read();
  const Scene s = load_scene(scene);
  REQUIRE(s.shapes.size() == 20);
  const Geometry g = s.make_geometry();
  CHECK(g.triangle_count() == 20u * 2 * 150 * 150);
  const long long read = bytes_read() - before;
  INFO("read " << read << " bytes for a " << size << "-byte OBJ listed 20 times");
  CHECK(read < 2 * size);
  // Changed on disk (size and modification time): read again, the new mesh.
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  dir.write("grid.obj", grid_obj(10, 1.0));
  const TriangleMesh m = read_obj(obj, 2.0, {0, 0, 1});
  CHECK(m.faces.size() == 200u);
  CHECK(m.vertices[0].z == Approx(3.0));  // z = 1, scaled by 2, moved by 1
}

TEST_CASE("OBJ: a path that is not a regular file is refused without blocking", "[obj]") {
  test::TempDir dir("objfifo");
  const std::string fifo = dir.file("pipe.obj");
  REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::alarm(20);  // opening a FIFO without a writer would wait forever
    try {
      (void)read_obj(fifo);
    } catch (const InputError&) {
      ::_exit(0);
    }
    ::_exit(1);
  }
  int st = 0;
  ::waitpid(pid, &st, 0);
  CHECK(WIFEXITED(st));
  CHECK(WEXITSTATUS(st) == 0);
}
