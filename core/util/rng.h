#pragma once
// Counter-based randomness: every stream is a pure function of
// (seed, index, dimension tag), so results do not depend on thread count or
// scheduling. PCG32 (O'Neill 2014) driven from a SplitMix64 hash of the key.
#include <cstdint>

namespace bs {

inline uint64_t splitmix64(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

inline uint64_t hash_key(uint64_t seed, uint64_t a, uint64_t b = 0) {
  return splitmix64(splitmix64(splitmix64(seed) ^ a) ^ (b * 0xD1B54A32D192ED03ull));
}

class Sampler {
 public:
  // One stream per (seed, a, b): e.g. (seed, pixel index, sample index).
  Sampler(uint64_t seed, uint64_t a, uint64_t b = 0) {
    const uint64_t k = hash_key(seed, a, b);
    state_ = 0;
    inc_ = (splitmix64(k ^ 0x5851F42D4C957F2Dull) << 1u) | 1u;
    next_u32();
    state_ += k;
    next_u32();
  }
  uint32_t next_u32() {
    const uint64_t old = state_;
    state_ = old * 6364136223846793005ull + inc_;
    const uint32_t xorshifted = static_cast<uint32_t>(((old >> 18u) ^ old) >> 27u);
    const uint32_t rot = static_cast<uint32_t>(old >> 59u);
    return (xorshifted >> rot) | (xorshifted << ((-rot) & 31));
  }
  // Uniform in [0, 1) with 53 random bits.
  double next() {
    const uint64_t hi = next_u32(), lo = next_u32();
    return static_cast<double>(((hi << 32) | lo) >> 11) * 0x1.0p-53;
  }

 private:
  uint64_t state_ = 0, inc_ = 1;
};

}  // namespace bs
