// libpng reports errors by longjmp: the function that calls setjmp holds no
// object with a destructor, and the error text goes out through a plain
// buffer, so nothing is skipped when libpng jumps back.
#include "core/util/image_png.h"

#include <fmt/format.h>
#include <png.h>

#include <csetjmp>
#include <cstring>
#include <stdexcept>

namespace bs {
namespace {

struct PngSink {
  std::vector<unsigned char>* bytes;
  char error[256];
};

void on_write(png_structp png, png_bytep data, png_size_t n) {
  auto* sink = static_cast<PngSink*>(png_get_io_ptr(png));
  sink->bytes->insert(sink->bytes->end(), data, data + n);
}
void on_flush(png_structp) {}
void on_error(png_structp png, png_const_charp msg) {
  auto* sink = static_cast<PngSink*>(png_get_error_ptr(png));
  std::snprintf(sink->error, sizeof sink->error, "%s", msg);
  png_longjmp(png, 1);
}
void on_warning(png_structp, png_const_charp) {}

// Returns false with sink->error set on failure.
// channels: 1 (grey) or 3 (RGB), 8 bits each.
bool encode(int width, int height, int channels, const unsigned char* pixels, PngSink* sink) {
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, sink, on_error, on_warning);
  if (!png) {
    std::snprintf(sink->error, sizeof sink->error, "out of memory");
    return false;
  }
  png_infop info = png_create_info_struct(png);
  if (!info || setjmp(png_jmpbuf(png))) {
    if (!info) std::snprintf(sink->error, sizeof sink->error, "out of memory");
    png_destroy_write_struct(&png, info ? &info : nullptr);
    return false;
  }
  png_set_write_fn(png, sink, on_write, on_flush);
  // Level 3: a preview is rewritten with every output; higher levels cost
  // several times the time for a few percent.
  png_set_compression_level(png, 3);
  png_set_IHDR(png, info, static_cast<png_uint_32>(width), static_cast<png_uint_32>(height), 8, channels == 3 ? PNG_COLOR_TYPE_RGB : PNG_COLOR_TYPE_GRAY,
               PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_set_sRGB(png, info, PNG_sRGB_INTENT_PERCEPTUAL);
  png_write_info(png, info);
  for (int y = 0; y < height; ++y)
    png_write_row(png, const_cast<png_bytep>(pixels + static_cast<size_t>(y) * static_cast<size_t>(width) * channels));
  png_write_end(png, info);
  png_destroy_write_struct(&png, &info);
  return true;
}

}  // namespace

namespace {

std::vector<unsigned char> encode_png(int width, int height, int channels, const unsigned char* pixels,
                                      const std::string& path) {
  if (width <= 0 || height <= 0)
    throw std::runtime_error(fmt::format("cannot write '{}': empty image ({} x {})", path, width, height));
  std::vector<unsigned char> bytes;
  bytes.reserve(static_cast<size_t>(width) * static_cast<size_t>(height) * channels / 2 + 1024);
  PngSink sink{&bytes, {}};
  if (!encode(width, height, channels, pixels, &sink))
    throw std::runtime_error(fmt::format("cannot write '{}': {}", path, sink.error));
  return bytes;
}

}  // namespace

std::vector<unsigned char> encode_png_gray8(int width, int height, const unsigned char* pixels,
                                            const std::string& path) {
  return encode_png(width, height, 1, pixels, path);
}

std::vector<unsigned char> encode_png_rgb8(int width, int height, const unsigned char* pixels,
                                           const std::string& path) {
  return encode_png(width, height, 3, pixels, path);
}

}  // namespace bs
