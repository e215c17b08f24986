// libFuzzer target: the scene parser must refuse any byte string with an
// InputError (never crash, hang or allocate without bound).
#include <cstddef>
#include <cstdint>
#include <string>

#include "core/util/error.h"
#include "core/scene/scene.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
  if (j.is_discarded()) return 0;
  try {
    bs::Scene s = bs::parse_scene(std::move(j), "fuzz.json", "/nonexistent");
    (void)s;
  } catch (const bs::InputError&) {
  }
  return 0;
}
