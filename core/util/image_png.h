#pragma once
// 8-bit grey and RGB PNG encoding in memory through libpng (the previews of
// core/util/image.h and core/util/preview.h). A header of its own: only image.cpp needs it.
#include <string>
#include <vector>

namespace bs {

// pixels: width*height bytes, row-major, row 0 at the top. Throws
// std::runtime_error naming path (messages only) on failure.
std::vector<unsigned char> encode_png_gray8(int width, int height, const unsigned char* pixels,
                                            const std::string& path);
// pixels: width*height*3 bytes, R G B, sRGB.
std::vector<unsigned char> encode_png_rgb8(int width, int height, const unsigned char* pixels,
                                           const std::string& path);

}  // namespace bs
