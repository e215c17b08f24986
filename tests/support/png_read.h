#pragma once
// Decodes a PNG in memory with libpng's simplified reader, independent of the
// writer's code path: the tests of the previews read back what users see.
#include <png.h>

#include <stdexcept>
#include <string>
#include <vector>

namespace bs::test {

struct DecodedPng {
  int width = 0, height = 0, channels = 0;  // channels: 1 grey, 3 RGB (as stored)
  std::vector<unsigned char> px;            // decoded as stored: grey or RGB, row 0 at the top
};

inline DecodedPng decode_png(const std::vector<unsigned char>& bytes) {
  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_memory(&image, bytes.data(), bytes.size()))
    throw std::runtime_error(std::string("not a PNG: ") + image.message);
  DecodedPng d;
  d.width = static_cast<int>(image.width);
  d.height = static_cast<int>(image.height);
  d.channels = (image.format & PNG_FORMAT_FLAG_COLOR) ? 3 : 1;
  image.format = d.channels == 3 ? PNG_FORMAT_RGB : PNG_FORMAT_GRAY;
  d.px.resize(PNG_IMAGE_SIZE(image));
  if (!png_image_finish_read(&image, nullptr, d.px.data(), 0, nullptr))
    throw std::runtime_error(std::string("PNG decode failed: ") + image.message);
  return d;
}

}  // namespace bs::test
