#include "hash.h"

#include <fmt/format.h>

#include "core/util/rng.h"

namespace bs::cmp {

std::string hash_hex(const std::string& bytes) {
  uint64_t a = 0xcbf29ce484222325ull, b = 0x84222325cbf29ce4ull;
  for (unsigned char c : bytes) {
    a = (a ^ c) * 0x100000001b3ull;
    b = (b ^ (c + 0x9bu)) * 0x100000001b3ull;
  }
  a = splitmix64(a ^ bytes.size());
  b = splitmix64(b + 0x632be59bd9b4e019ull * bytes.size());
  return fmt::format("{:016x}{:016x}", a, b);
}

std::string hash_json(const nlohmann::json& j) { return hash_hex(j.dump()); }

}  // namespace bs::cmp
