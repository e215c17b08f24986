// libFuzzer target: the EXR reader used by --resume (core/util/image_exr.h's
// decode_exr, what read_exr runs on a file's bytes), on arbitrary bytes.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "core/util/error.h"
#include "core/util/image_exr.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    const bs::Image img = bs::decode_exr(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz.exr");
    (void)img;
  } catch (const bs::InputError&) {
  }
  return 0;
}
