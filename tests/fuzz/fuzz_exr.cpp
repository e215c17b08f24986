// libFuzzer target: the EXR reader used by --resume, on arbitrary bytes.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>

#include "core/error.h"
#include "core/image.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = "/tmp/bs_fuzz_exr_" + std::to_string(::getpid()) + ".exr";
  FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) return 0;
  std::fwrite(data, 1, size, f);
  std::fclose(f);
  try {
    const bs::Image img = bs::read_exr(path);
    (void)img;
  } catch (const bs::InputError&) {
  }
  std::remove(path.c_str());
  return 0;
}
