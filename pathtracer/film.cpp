#include "pathtracer/film.h"

#include <fmt/format.h>

#include <bit>
#include <cmath>
#include <cstdlib>

#include "core/util/error.h"

namespace bs::pt {

Film::Film(int width, int height)
    : w_(width), h_(height), n_pix_(static_cast<size_t>(width) * height),
      s1_(n_pix_ * Channels::kCount, 0.0), s2_(n_pix_ * Channels::kCount, 0.0) {}

namespace {
constexpr uint64_t kMask21 = (1ull << 21) - 1;
std::string state_name(int c, int moment, int k) {
  return fmt::format("pt.state.{}.s{}.{}", channel_name(c), moment, k);
}
}  // namespace

Image Film::to_image() const {
  Image img(w_, h_);
  // Add every channel first: add_channel may move the planes.
  for (int c = 0; c < Channels::kCount; ++c) {
    img.add_channel(channel_name(c));
    img.add_channel(std::string(channel_name(c)) + ".var");
  }
  for (int c = 0; c < Channels::kCount; ++c)
    for (int moment = 1; moment <= 2; ++moment)
      for (int k = 0; k < 3; ++k) img.add_channel(state_name(c, moment, k));
  const double n = static_cast<double>(passes_);
  for (int c = 0; c < Channels::kCount; ++c) {
    auto& mean = img.data[static_cast<size_t>(img.channel_index(channel_name(c)))];
    auto& var = img.data[static_cast<size_t>(img.channel_index(std::string(channel_name(c)) + ".var"))];
    for (size_t p = 0; p < n_pix_; ++p) {
      const double s1 = s1_[p * Channels::kCount + c], s2 = s2_[p * Channels::kCount + c];
      mean[p] = passes_ ? static_cast<float>(s1 / n) : 0.0f;
      var[p] = passes_ > 1 ? static_cast<float>(std::max(0.0, s2 - s1 * s1 / n) / (n * (n - 1))) : 0.0f;
    }
  }
  for (int c = 0; c < Channels::kCount; ++c)
    for (int moment = 1; moment <= 2; ++moment) {
      const std::vector<double>& src = moment == 1 ? s1_ : s2_;
      std::vector<float>* parts[3];
      for (int k = 0; k < 3; ++k) parts[k] = &img.data[static_cast<size_t>(img.channel_index(state_name(c, moment, k)))];
      for (size_t p = 0; p < n_pix_; ++p) {
        const uint64_t bits = std::bit_cast<uint64_t>(src[p * Channels::kCount + c]);
        (*parts[0])[p] = static_cast<float>(bits >> 42);
        (*parts[1])[p] = static_cast<float>((bits >> 21) & kMask21);
        (*parts[2])[p] = static_cast<float>(bits & kMask21);
      }
    }
  img.meta["samples"] = std::to_string(passes_);
  std::string state;
  for (int c = 0; c < Channels::kCount; ++c) {
    const double s1 = sum1_[c], s2 = sum2_[c];
    const double var = passes_ > 1 ? std::max(0.0, s2 - s1 * s1 / n) / (n * (n - 1)) : 0.0;
    img.meta[fmt::format("pt.image_sum.{}", channel_name(c))] =
        fmt::format("{:.17g} {:.17g}", passes_ ? s1 / n : 0.0, std::sqrt(var));
    state += fmt::format("{}{:a} {:a}", c ? " " : "", s1, s2);
  }
  img.meta["pt.state.image_sum"] = state;
  // Degrees of freedom of the .var channels (passes are the batches): how
  // noisy the variance estimates are themselves (compare's error interval).
  img.meta["variance_dof"] = std::to_string(passes_ > 0 ? passes_ - 1 : 0);
  return img;
}

void Film::load(const Image& img) {
  if (img.width != w_ || img.height != h_)
    throw InputError(fmt::format("resume: image is {}x{}, the scene renders {}x{}", img.width, img.height, w_, h_));
  for (int c = 0; c < Channels::kCount; ++c)
    for (int moment = 1; moment <= 2; ++moment) {
      std::vector<double>& dst = moment == 1 ? s1_ : s2_;
      for (int k = 0; k < 3; ++k)
        if (img.channel_index(state_name(c, moment, k)) < 0)
          throw InputError(fmt::format("resume: the file lacks channel '{}' (not a pathtracer output?)",
                                       state_name(c, moment, k)));
      for (size_t p = 0; p < n_pix_; ++p) {
        uint64_t bits = 0;
        for (int k = 0; k < 3; ++k) {
          const float f = img.channel(state_name(c, moment, k))[p];
          if (!(f >= 0 && f < (k == 0 ? 4194304.0f : 2097152.0f)) || f != std::floor(f))
            throw InputError(fmt::format("resume: channel '{}' is corrupt", state_name(c, moment, k)));
          bits = (bits << (k == 0 ? 0 : 21)) | static_cast<uint64_t>(f);
        }
        dst[p * Channels::kCount + c] = std::bit_cast<double>(bits);
      }
    }
  const auto st = img.meta.find("pt.state.image_sum");
  if (st == img.meta.end()) throw InputError("resume: the file has no 'pt.state.image_sum' metadata");
  {
    const char* q = st->second.c_str();
    for (int c = 0; c < Channels::kCount; ++c) {
      char* end = nullptr;
      sum1_[c] = std::strtod(q, &end);
      if (end == q) throw InputError("resume: 'pt.state.image_sum' is corrupt");
      q = end;
      sum2_[c] = std::strtod(q, &end);
      if (end == q) throw InputError("resume: 'pt.state.image_sum' is corrupt");
      q = end;
    }
  }
  const auto it = img.meta.find("samples");
  if (it == img.meta.end()) throw InputError("resume: the file has no 'samples' metadata");
  passes_ = std::stoull(it->second);
}

}  // namespace bs::pt
