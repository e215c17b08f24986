// EXR write time and size per compression of each part (core/util/image_exr.h),
// and the cost of the first write of a process (start-up, issue 19.2).
//   bench_exr_write [--repeats N] [--first-only] [FILE.exr ...]
// Images: "render4", a synthetic 640x480 narrowbeam render output (medium,
// medium.var, single, multiple; smooth glow with Monte Carlo-like noise), then
// each FILE (e.g. a 640x480 pathtracer output: 10 image channels, 30 state),
// read and re-encoded. Times are the minimum over repeats, wall and CPU of the
// process (the bench is single-threaded; on a loaded machine wall >> CPU), of
// encode_exr (in memory) and of write_exr (encode, checked write, fsync,
// rename) for the default layout.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "core/util/image.h"
#include "core/util/image_exr.h"

namespace {
double now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

bs::Image render4(int w, int h) {
  bs::Image img(w, h);
  std::mt19937 rng(7);
  std::normal_distribution<float> n(0.0f, 1.0f);
  auto& m = img.add_channel("medium");
  auto& var = img.add_channel("medium.var");
  auto& s = img.add_channel("single");
  auto& ms = img.add_channel("multiple");
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const size_t i = static_cast<size_t>(y) * w + x;
      const double dx = (x - 0.5 * w) / (0.1 * w), dy = (y - 0.5 * h) / h;
      s[i] = static_cast<float>(std::exp(-dx * dx) * (1.2 - dy)) * (1.0f + 0.05f * n(rng));
      ms[i] = static_cast<float>(0.01 * (1 + dy) + 0.3 * std::exp(-0.1 * dx * dx)) * (1.0f + 0.05f * n(rng));
      m[i] = s[i] + ms[i];
      var[i] = 0.0025f * m[i] * m[i] * (1.0f + 0.2f * n(rng));
    }
  img.meta["method"] = "bench";
  return img;
}

double cpu() { return static_cast<double>(std::clock()) / CLOCKS_PER_SEC; }

struct Times {
  double wall = 1e30, cpu = 1e30;
};
template <class F>
Times best_of(int repeats, F&& f) {
  Times best;
  for (int r = 0; r < repeats; ++r) {
    const double a = now(), c = cpu();
    f();
    best.wall = std::min(best.wall, now() - a);
    best.cpu = std::min(best.cpu, cpu() - c);
  }
  return best;
}
}  // namespace

int main(int argc, char** argv) {
  const double t0 = now(), c0 = cpu();
  int repeats = 10;
  bool first_only = false;
  std::vector<std::string> files;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--repeats" && i + 1 < argc) repeats = std::max(1, std::atoi(argv[++i]));
    else if (a == "--first-only") first_only = true;
    else files.push_back(a);
  }
  // A private folder (mkdtemp), not a predictable name in /tmp.
  std::string dir_template = (std::filesystem::temp_directory_path() / "bench_exr_write.XXXXXX").string();
  if (!::mkdtemp(dir_template.data())) {
    std::perror("mkdtemp");
    return 1;
  }
  const std::filesystem::path dir(dir_template);
  const std::string out = (dir / "out.exr").string();
  std::vector<std::pair<std::string, bs::Image>> images;
  images.emplace_back("render4", render4(640, 480));
  const double t_made = now(), c_made = cpu();
  bs::write_exr(out, images[0].second);  // the process's first EXR write: nothing loaded before
  const double t_first = now(), c_first = cpu();
  std::printf("first write_exr of the process (render4, 640x480, 4 channels + Y): %.2f ms wall, %.2f ms CPU "
              "(from process start: %.2f ms wall, %.2f ms CPU)\n",
              1e3 * (t_first - t_made), 1e3 * (c_first - c_made), 1e3 * (t_first - t0), 1e3 * (c_first - c0));
  for (const auto& f : files) images.emplace_back(std::filesystem::path(f).filename().string(), bs::read_exr(f));
  if (!first_only) {
    using C = bs::ExrCompression;
    const C all[] = {C::none, C::rle, C::zips, C::zip, C::piz};
    std::printf("%-16s %4s %-5s %-5s %9s %9s %9s %9s %10s %6s\n", "image", "chan", "part0", "part1", "enc_wall",
                "enc_cpu", "wr_wall", "wr_cpu", "bytes", "ratio");
    for (const auto& [name, img] : images) {
      const double raw = 4.0 * img.width * img.height * static_cast<double>(img.channels.size());
      const bool has_state = std::any_of(img.channels.begin(), img.channels.end(),
                                         [](const std::string& c) { return bs::is_state_channel(c); });
      for (C image_c : all)
        for (C state_c : all) {
          if (!has_state && state_c != C::none) continue;
          // The image part over every state compression with state none, and
          // the state part over every one with the image part none.
          if (image_c != C::none && state_c != C::none && image_c != state_c) continue;
          bs::ExrLayout layout;
          layout.image = image_c;
          layout.state = state_c;
          size_t bytes = 0;
          const Times enc = best_of(repeats, [&] { bytes = bs::encode_exr(img, out, layout).size(); });
          const bool is_default = image_c == bs::ExrLayout{}.image && state_c == bs::ExrLayout{}.state;
          char wr[64] = "        -         -";
          if (is_default) {
            const Times w = best_of(repeats, [&] { bs::write_exr(out, img); });
            std::snprintf(wr, sizeof wr, "%9.2f %9.2f", 1e3 * w.wall, 1e3 * w.cpu);
          }
          std::printf("%-16s %4zu %-5s %-5s %9.2f %9.2f %s %10zu %6.3f%s\n", name.c_str(), img.channels.size(),
                      bs::to_string(image_c), has_state ? bs::to_string(state_c) : "-", 1e3 * enc.wall,
                      1e3 * enc.cpu, wr, bytes, bytes / raw, is_default ? "  <- default" : "");
        }
    }
  }
  std::filesystem::remove_all(dir);
}
