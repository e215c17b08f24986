#include "reference_chunks.h"

#include <fmt/format.h>

#include <stdexcept>

#include "core/util/rng.h"

namespace bs::cmp {

uint64_t chunk_seed(uint64_t seed, uint64_t k) {
  if (k == 0) return seed;
  // 62 bits, the range a sweep's seeds have (sweep.cpp), so a chunk's seed
  // could be given to the tools by hand.
  return splitmix64(seed ^ splitmix64(k * 0x9E3779B97F4A7C15ull)) & ((uint64_t{1} << 62) - 1);
}

namespace {

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// Metadata that describes one run, not the merged reference.
bool per_run_meta(const std::string& k) {
  static const char* const exact[] = {"cache_key",   "content_hash", "job",    "wall_time_s", "preprocess_s",
                                      "samples_done", "timing_repeats", "timing", "moments",     "totals",
                                      "seed",        "samples",      "variance_dof"};
  for (const char* e : exact)
    if (k == e) return true;
  return k.rfind("pt.state", 0) == 0 || k.rfind("pt.image_sum", 0) == 0;
}

}  // namespace

Image merge_chunks(const std::vector<ChunkInput>& chunks) {
  if (chunks.empty()) throw std::runtime_error("merge_chunks: no chunks");
  const Image& first = *chunks.front().out;
  double n_total = 0, dof = 0;
  for (const auto& c : chunks) {
    const Image& im = *c.out;
    if (im.width != first.width || im.height != first.height || im.channels != first.channels)
      throw std::runtime_error(fmt::format("reference chunk {} is {}x{} with {} channels, chunk {} {}x{} with {}",
                                           c.key, im.width, im.height, im.channels.size(), chunks.front().key,
                                           first.width, first.height, first.channels.size()));
    if (c.samples == 0) throw std::runtime_error(fmt::format("reference chunk {} has no samples", c.key));
    n_total += static_cast<double>(c.samples);
    const auto it = im.meta.find("variance_dof");
    dof += it == im.meta.end() ? 0.0 : std::stod(it->second);
  }
  Image out(first.width, first.height);
  const size_t n_pix = static_cast<size_t>(first.width) * static_cast<size_t>(first.height);
  for (const std::string& name : first.channels) {
    if (ends_with(name, ".var") || first.channel_index(name + ".var") < 0) continue;
    std::vector<double> mean(n_pix, 0.0), var(n_pix, 0.0);
    for (const auto& c : chunks) {
      const double w = static_cast<double>(c.samples) / n_total;
      const auto& m = c.out->channel(name);
      const auto& v = c.out->channel(name + ".var");
      for (size_t p = 0; p < n_pix; ++p) {
        mean[p] += w * static_cast<double>(m[p]);
        var[p] += w * w * static_cast<double>(v[p]);
      }
    }
    auto& om = out.add_channel(name);
    auto& ov = out.add_channel(name + ".var");
    for (size_t p = 0; p < n_pix; ++p) {
      om[p] = static_cast<float>(mean[p]);
      ov[p] = static_cast<float>(var[p]);
    }
  }
  for (const auto& [k, v] : first.meta)
    if (!per_run_meta(k)) out.meta[k] = v;
  std::string keys, seeds;
  for (const auto& c : chunks) {
    keys += (keys.empty() ? "" : " ") + c.key;
    const auto s = c.out->meta.find("seed");
    seeds += (seeds.empty() ? "" : " ") + (s == c.out->meta.end() ? std::string("?") : s->second);
  }
  out.meta["reference_chunks"] = std::to_string(chunks.size());
  out.meta["reference_chunk_keys"] = keys;
  out.meta["reference_chunk_seeds"] = seeds;
  out.meta["samples"] = fmt::format("{:.0f}", n_total);
  out.meta["variance_dof"] = fmt::format("{:.0f}", dof);
  return out;
}

}  // namespace bs::cmp
