// Output safety (issue 16 items 6 and 7): a full disk fails the write and
// keeps the old output (also when the image fits OpenEXR's buffer, which
// once gave a 0-byte file and success); temporaries are fresh files, unique
// per call, mode 0600 until complete, never a link planted in their place;
// the final file keeps the mode of the one it replaces; outputs that are not
// regular files (FIFO, device node, directory, symbolic link) are refused,
// never replaced, and so are inputs that are not regular files.
//
// The full disk is real where the test may mount a small tmpfs (root or
// CAP_SYS_ADMIN); elsewhere those checks are skipped with a warning, and the
// same failures are injected through core's write seam (fileio.h, testing::).
#include <fcntl.h>
#include <sys/mount.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <fmt/format.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

#include "core/util/error.h"
#include "core/util/fileio.h"
#include "core/util/image.h"
#include "core/scene/scene.h"
#include "tmpdir.h"

using namespace bs;
namespace fs = std::filesystem;

using bs::test::listing;
using bs::test::slurp;

namespace {

Image small_image(float v) {
  Image img(8, 6);
  auto& a = img.add_channel("medium");
  for (size_t i = 0; i < a.size(); ++i) a[i] = v + static_cast<float>(i);
  img.meta["seed"] = "1";
  return img;
}

mode_t mode_of(const std::string& f) {
  struct stat st {};
  REQUIRE(::lstat(f.c_str(), &st) == 0);
  return st.st_mode;
}

// A tmpfs of `size` mounted on dir/disk, so that a full disk is real.
class SmallDisk {
 public:
  SmallDisk(const test::TempDir& dir, const std::string& size) : path_(dir.path() / "disk") {
    fs::create_directories(path_);
    if (::mount("tmpfs", path_.c_str(), "tmpfs", MS_NOSUID | MS_NODEV, ("size=" + size).c_str()) == 0)
      mounted_ = true;
    else
      why_ = std::strerror(errno);
  }
  ~SmallDisk() {
    if (mounted_) ::umount2(path_.c_str(), MNT_DETACH);
  }
  SmallDisk(const SmallDisk&) = delete;
  SmallDisk& operator=(const SmallDisk&) = delete;
  bool ok() const { return mounted_; }
  const std::string& why() const { return why_; }
  std::string file(const std::string& name) const { return (path_ / name).string(); }
  const fs::path& path() const { return path_; }
  // Writes a filler file until the disk is full, then gives back `room` bytes.
  void fill(size_t room = 0) const {
    const std::string f = file("filler");
    const int fd = ::open(f.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
    REQUIRE(fd >= 0);
    const std::string block(4096, 'x');
    off_t size = 0;
    for (;;) {
      const ssize_t n = ::write(fd, block.data(), block.size());
      if (n <= 0) break;
      size += n;
    }
    ::close(fd);
    REQUIRE(::truncate(f.c_str(), std::max<off_t>(0, size - static_cast<off_t>(room))) == 0);
  }

 private:
  fs::path path_;
  bool mounted_ = false;
  std::string why_;
};

#define BS_NEED_DISK(disk)                                                                                       \
  if (!(disk).ok()) {                                                                                            \
    WARN("skipped: cannot mount a small tmpfs for a real full disk (" << (disk).why() << "; needs root)");       \
    return;                                                                                                      \
  }

std::vector<std::string> temporaries(const fs::path& dir) {
  std::vector<std::string> t;
  for (const auto& n : listing(dir))
    if (n.find(".tmp-") != std::string::npos) t.push_back(n);
  return t;
}

}  // namespace

TEST_CASE("a full disk fails write_exr and keeps the old output, also for an image in OpenEXR's buffer",
          "[fileio][safe_write]") {
  test::TempDir dir("fulldisk");
  SmallDisk disk(dir, "256k");
  BS_NEED_DISK(disk);
  const std::string out = disk.file("out.exr"), json = disk.file("out.json");
  write_exr(out, small_image(1.0f));
  atomic_write_text(json, "{\"old\": true}\n");
  const std::string old_exr = slurp(out);
  REQUIRE(old_exr.size() > 100);
  disk.fill();
  CHECK_THROWS(write_exr(out, small_image(2.0f)));  // 8 x 6 floats: well inside any write buffer
  CHECK_THROWS(atomic_write_text(json, "{\"new\": true}\n"));
  CHECK(slurp(out) == old_exr);
  CHECK(slurp(json) == "{\"old\": true}\n");
  CHECK(read_exr(out).channel("medium")[0] == 1.0f);
  CHECK(temporaries(disk.path()).empty());
  // With room again the same writes succeed.
  fs::remove(disk.file("filler"));
  write_exr(out, small_image(2.0f));
  CHECK(read_exr(out).channel("medium")[0] == 2.0f);
}

TEST_CASE("temporaries are fresh, unique per call, mode 0600 until complete", "[fileio][safe_write]") {
  test::TempDir dir("tmpnames");
  const std::string f = dir.file("result.json");
  std::string outer, inner;
  mode_t outer_mode = 0;
  // An overlapping write of the same output (another thread, or a checkpoint
  // while the final write runs) must not share the temporary.
  atomic_write(f, [&](const std::string& tmp) {
    outer = tmp;
    struct stat st {};
    if (::lstat(tmp.c_str(), &st) == 0) outer_mode = st.st_mode;  // created before the writer runs
    atomic_write(f, [&](const std::string& tmp2) {
      inner = tmp2;
      std::ofstream(tmp2) << "inner";
    });
    std::ofstream(tmp) << "outer";
  });
  CHECK(outer != inner);
  CHECK(slurp(f) == "outer");
  CHECK(S_ISREG(outer_mode));
  CHECK((outer_mode & 07777) == 0600);  // nobody reads a half-written output
  CHECK(fs::path(outer).parent_path() == fs::path(f).parent_path());
  CHECK(fs::path(outer).extension() == ".json");
  CHECK(listing(dir.path()) == std::vector<std::string>{"result.json"});
}

TEST_CASE("the final file has the mode of the file it replaces, else 0666 less the umask", "[fileio][safe_write]") {
  test::TempDir dir("modes");
  const mode_t mask = ::umask(022);
  const std::string f = dir.file("a.exr");
  write_exr(f, small_image(1.0f));
  CHECK((mode_of(f) & 07777) == 0644);
  REQUIRE(::chmod(f.c_str(), 0640) == 0);
  write_exr(f, small_image(2.0f));
  CHECK((mode_of(f) & 07777) == 0640);
  atomic_write_text(dir.file("b.txt"), "b");
  CHECK((mode_of(dir.file("b.txt")) & 07777) == 0644);
  ::umask(mask);
}

TEST_CASE("a link planted where a temporary could be is never written through", "[fileio][safe_write]") {
  test::TempDir dir("planted");
  const std::string victim = dir.write("victim.txt", "do not touch");
  const std::string f = dir.file("result.json");
  // The name the temporary once had ("<stem>.tmp-<pid><ext>"), and a few more.
  for (const std::string& name : {fmt::format("result.tmp-{}.json", ::getpid()), std::string("result.tmp-.json")})
    fs::create_symlink(victim, dir.file(name));
  atomic_write_text(f, "new content");
  CHECK(slurp(victim) == "do not touch");
  CHECK(slurp(f) == "new content");
  CHECK(S_ISREG(mode_of(f)));
}

TEST_CASE("outputs that are not regular files are refused, never replaced", "[fileio][safe_write]") {
  test::TempDir dir("special");
  const std::string fifo = dir.file("fifo.exr");
  REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
  const std::string target = dir.write("target.exr", "precious");
  const std::string link = dir.file("link.exr");
  fs::create_symlink(target, link);
  const std::string sub = dir.file("sub.exr");
  fs::create_directory(sub);
  std::vector<std::string> specials = {fifo, link, sub};
  const std::string dev = dir.file("null.exr");
  if (::mknod(dev.c_str(), S_IFCHR | 0600, makedev(1, 3)) == 0) specials.push_back(dev);
  else WARN("no device node checked (mknod: " << std::strerror(errno) << ")");
  for (const std::string& p : specials) {
    INFO(p);
    const mode_t before = mode_of(p);
    CHECK_THROWS_AS(check_writable(p), InputError);
    CHECK_THROWS_AS(atomic_write_text(p, "x"), InputError);
    CHECK_THROWS_AS(write_exr(p, small_image(1.0f)), InputError);
    CHECK(mode_of(p) == before);
  }
  CHECK(slurp(target) == "precious");
  CHECK(temporaries(dir.path()).empty());
}

namespace {
// Runs f in a child process with an alarm: a reader that blocks (a FIFO) or
// spins (/dev/zero) is a failure, not a hung test run.
bool refuses_in_time(const std::function<void()>& f) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::alarm(20);
    try {
      f();
    } catch (const InputError&) {
      ::_exit(0);
    } catch (...) {
      ::_exit(2);
    }
    ::_exit(1);
  }
  int st = 0;
  ::waitpid(pid, &st, 0);
  return WIFEXITED(st) && WEXITSTATUS(st) == 0;
}
}  // namespace

TEST_CASE("inputs that are not regular files are refused before they are opened", "[fileio][safe_write]") {
  test::TempDir dir("special_in");
  const std::string fifo = dir.file("in.exr");
  REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
  for (const std::string& p : {std::string("/dev/zero"), fifo, dir.path().string()}) {
    INFO(p);
    CHECK(refuses_in_time([&] { (void)read_exr(p); }));
    CHECK(refuses_in_time([&] { (void)load_scene(p); }));
    CHECK(refuses_in_time([&] { (void)read_text_file(p); }));
    try {
      (void)read_text_file(p);
    } catch (const InputError& e) {
      CHECK(std::string(e.what()).find("not a regular file") != std::string::npos);
    }
  }
}

namespace {
// Injected write failures (fileio.h testing::): every write goes to /dev/full,
// whose writes fail with ENOSPC, once `budget` bytes have passed.
int g_dev_full = -1;
size_t g_budget = 0;
ssize_t full_after_budget(int fd, const void* buf, size_t n) {
  if (g_budget == 0) return ::write(g_dev_full, buf, n);
  const size_t k = std::min(n, g_budget);
  g_budget -= k;
  return ::write(fd, buf, k);
}
struct InjectFullDisk {
  explicit InjectFullDisk(size_t budget) {
    g_dev_full = ::open("/dev/full", O_WRONLY | O_CLOEXEC);
    REQUIRE(g_dev_full >= 0);
    g_budget = budget;
    testing::set_write_function(full_after_budget);
  }
  ~InjectFullDisk() {
    testing::set_write_function(nullptr);
    ::close(g_dev_full);
  }
};
}  // namespace

TEST_CASE("an injected full disk (ENOSPC from /dev/full) fails every writer and keeps the old file",
          "[fileio][safe_write]") {
  test::TempDir dir("inject");
  const std::string exr = dir.file("a.exr"), png = dir.file("a.png"), txt = dir.file("a.json");
  write_exr(exr, small_image(1.0f));
  write_png_preview(png, small_image(1.0f), "medium");
  atomic_write_text(txt, "old");
  const std::string old_exr = slurp(exr), old_png = slurp(png);
  for (size_t budget : {size_t{0}, size_t{1}, size_t{100}}) {
    INFO("bytes before the disk is full: " << budget);
    {
      InjectFullDisk full(budget);
      CHECK_THROWS_WITH(write_exr(exr, small_image(2.0f)), Catch::Contains("No space left on device"));
    }
    {
      InjectFullDisk full(budget);
      CHECK_THROWS_WITH(write_png_preview(png, small_image(2.0f), "medium"), Catch::Contains("No space left"));
    }
    {
      InjectFullDisk full(budget);
      CHECK_THROWS_WITH(atomic_write_text(txt, std::string(1000, 'n')), Catch::Contains(txt));
    }
    CHECK(slurp(exr) == old_exr);
    CHECK(slurp(png) == old_png);
    CHECK(slurp(txt) == "old");
    CHECK(temporaries(dir.path()).empty());
  }
}

TEST_CASE("OutputSet: a write failing on the last output replaces none of them", "[fileio][safe_write]") {
  test::TempDir dir("outputset");
  const std::string a = dir.file("psi.exr"), b = dir.file("psi.json"), c = dir.file("psi.csv");
  for (const auto& f : {a, b, c}) atomic_write_text(f, "old " + f);
  const std::string exr = [&] {
    const auto bytes = encode_exr(small_image(3.0f), a);
    return std::string(byte_view(bytes));
  }();
  {
    // The EXR and the JSON fit, the CSV does not.
    InjectFullDisk full(exr.size() + 10);
    OutputSet set;
    set.add(a, exr);
    set.add(b, "0123456789");
    CHECK_THROWS_WITH(set.add(c, std::string(5000, 'c')), Catch::Contains(c) && Catch::Contains("No space left"));
  }
  for (const auto& f : {a, b, c}) CHECK(slurp(f) == "old " + f);
  CHECK(temporaries(dir.path()).empty());
  // Not committed: nothing replaced, nothing left.
  {
    OutputSet set;
    set.add(a, exr);
  }
  CHECK(slurp(a) == "old " + a);
  CHECK(temporaries(dir.path()).empty());
  // Committed: all three, with the mode of the files they replace.
  REQUIRE(::chmod(b.c_str(), 0640) == 0);
  {
    OutputSet set;
    set.add(a, exr);
    set.add(b, "{}");
    set.add(c, "z\n");
    set.commit();
  }
  CHECK(read_exr(a).channel("medium")[0] == 3.0f);
  CHECK(slurp(b) == "{}");
  CHECK(slurp(c) == "z\n");
  CHECK((mode_of(b) & 07777) == 0640);
  CHECK(listing(dir.path()) == std::vector<std::string>{"psi.csv", "psi.exr", "psi.json"});
  // A destination that turned into a FIFO is refused at add().
  REQUIRE(::unlink(c.c_str()) == 0);
  REQUIRE(::mkfifo(c.c_str(), 0600) == 0);
  OutputSet set;
  set.add(a, exr);
  CHECK_THROWS_AS(set.add(c, "x"), InputError);
}
