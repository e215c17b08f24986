#include "core/util/output_check.h"

#include <fmt/format.h>

#include <cmath>

namespace bs {

std::vector<std::pair<std::string, size_t>> nonfinite_channels(const Image& img) {
  std::vector<std::pair<std::string, size_t>> bad;
  for (size_t c = 0; c < img.channels.size(); ++c) {
    size_t n = 0;
    for (const float v : img.data[c]) n += std::isfinite(v) ? 0 : 1;
    if (n) bad.emplace_back(img.channels[c], n);
  }
  return bad;
}

std::string nonfinite_path(const std::string& out) {
  const std::string ext = ".exr";
  const bool has_ext = out.size() > ext.size() && out.compare(out.size() - ext.size(), ext.size(), ext) == 0;
  return (has_ext ? out.substr(0, out.size() - ext.size()) : out) + ".nonfinite.exr";
}

void require_finite_output(const Image& img, const std::string& out) {
  const auto bad = nonfinite_channels(img);
  if (bad.empty()) return;
  const size_t values = static_cast<size_t>(img.width) * img.height;
  std::string what = fmt::format("{} of {} values of channel '{}'", bad[0].second, values, bad[0].first);
  for (size_t i = 1; i < bad.size() && i < 4; ++i) what += fmt::format(", {} of '{}'", bad[i].second, bad[i].first);
  if (bad.size() > 4) what += fmt::format(" and {} more channels", bad.size() - 4);
  const std::string debug = nonfinite_path(out);
  std::string where;
  try {
    write_exr(debug, img);
    where = fmt::format("written to '{}' for debugging", debug);
  } catch (const std::exception& e) {
    where = fmt::format("not written for debugging either ({})", e.what());
  }
  throw NonFiniteOutput(fmt::format("non-finite output: {} are NaN or infinite; '{}' not written, the image {}", what,
                                    out, where));
}

}  // namespace bs
