// Test-only: FLIP of two EXRs, for tests/python/test_flip_reference.py.
//   flip_probe REF.exr TEST.exr CHANNELS [--ldr] [--srgb] [--ppd X] [--start C] [--stop C]
//              [--exposures N] [--map OUT.exr] [--threads N]
// CHANNELS is one channel name (grey: R = G = B) or three, comma-separated
// ("R,G,B"). Prints one JSON object: mean, exposure range, width, height and
// the wall and CPU seconds flip_* took (--threads 1 for one core's time).
// --map writes the per-pixel map as channel "flip".
#include <chrono>
#include <cstdio>
#include <ctime>
#include <optional>
#include <sstream>

#include "compare/flip.h"
#include "core/cli.h"
#include "core/util/error.h"
#include "core/util/fileio.h"
#include "core/util/image.h"
#include "core/util/parallel.h"

namespace {

std::vector<std::string> split_channels(const std::string& s) {
  std::vector<std::string> names;
  std::stringstream in(s);
  for (std::string name; std::getline(in, name, ',');) names.push_back(name);
  if (names.size() != 1 && names.size() != 3)
    throw bs::InputError("flip_probe: channels '" + s + "' (allowed: one name, or three comma-separated)");
  return names;
}

std::vector<float> interleave(const bs::Image& img, const std::vector<std::string>& names) {
  const size_t n = static_cast<size_t>(img.width) * img.height, c = names.size();
  std::vector<float> out(n * c);
  for (size_t k = 0; k < c; ++k) {
    const std::vector<float>& plane = img.channel(names[k]);
    for (size_t i = 0; i < n; ++i) out[i * c + k] = plane[i];
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"FLIP of two EXRs (test-only probe)"};
  std::string ref_path, test_path, channels, map_path;
  bool ldr = false, srgb = false;
  double ppd = bs::cmp::kFlipDefaultPixelsPerDegree;
  std::optional<double> start, stop;
  int exposures = 0, threads = 0;
  app.add_option("reference", ref_path)->required();
  app.add_option("test", test_path)->required();
  app.add_option("channels", channels)->required();
  app.add_flag("--ldr", ldr, "LDR-FLIP (values in [0,1]); default HDR-FLIP");
  app.add_flag("--srgb", srgb, "LDR inputs are sRGB-encoded");
  app.add_option("--ppd", ppd, "pixels per degree");
  app.add_option("--start", start, "start exposure (stops)");
  app.add_option("--stop", stop, "stop exposure (stops)");
  app.add_option("--exposures", exposures, "number of exposures (0 = automatic)");
  app.add_option("--map", map_path, "write the FLIP map here (EXR, channel 'flip')");
  app.add_option("--threads", threads, "threads (0 = all cores)");
  bs::one_line_errors(app, "flip_probe");
  if (const int rc = bs::parse_cli(app, argc, argv, "flip_probe"); rc >= 0) return rc;
  return bs::run_tool("flip_probe", [&] {
    if (!map_path.empty()) bs::check_writable(map_path);
    bs::ThreadLimit limit(threads);
    const std::vector<std::string> names = split_channels(channels);
    const bs::Image ref = bs::read_exr(ref_path), test = bs::read_exr(test_path);
    if (ref.width != test.width || ref.height != test.height)
      throw bs::InputError("flip_probe: the images differ in size");
    const std::vector<float> r = interleave(ref, names), t = interleave(test, names);
    bs::cmp::FlipOptions o;
    o.pixels_per_degree = ppd;
    o.start_exposure = start;
    o.stop_exposure = stop;
    o.exposures = exposures;
    o.srgb_encoded = srgb;
    const int c = static_cast<int>(names.size());
    const auto t0 = std::chrono::steady_clock::now();
    const std::clock_t c0 = std::clock();
    const bs::cmp::FlipResult res = ldr ? bs::cmp::flip_ldr(r.data(), t.data(), ref.width, ref.height, c, o)
                                        : bs::cmp::flip_hdr(r.data(), t.data(), ref.width, ref.height, c, o);
    const double cpu_seconds = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;  // all threads
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!map_path.empty()) {
      bs::Image m(ref.width, ref.height);
      m.add_channel("flip") = res.map;
      bs::write_exr(map_path, m);
    }
    std::printf("{\"mean\": %.9g, \"start_exposure\": %.9g, \"stop_exposure\": %.9g, \"exposures\": %d, "
                "\"width\": %d, \"height\": %d, \"seconds\": %.6f, \"cpu_seconds\": %.6f}\n",
                res.mean, res.start_exposure, res.stop_exposure, res.exposures, ref.width, ref.height, seconds, cpu_seconds);
    return 0;
  });
}
