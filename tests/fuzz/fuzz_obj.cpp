// libFuzzer target: the OBJ reader on arbitrary bytes (through a temp file,
// as the tools read it).
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>

#include "core/util/error.h"
#include "core/scene/obj_reader.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = "/tmp/bs_fuzz_obj_" + std::to_string(::getpid()) + ".obj";
  FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) return 0;
  std::fwrite(data, 1, size, f);
  std::fclose(f);
  try {
    const bs::TriangleMesh m = bs::read_obj(path);
    (void)m;
  } catch (const bs::InputError&) {
  }
  std::remove(path.c_str());
  return 0;
}
