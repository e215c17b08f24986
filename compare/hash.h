#pragma once
// Stable content hashes for cache keys and configuration ids. Not
// cryptographic: two independent 64-bit FNV-1a streams, each finalised by
// SplitMix64, give 128 bits, so an accidental collision among a few million
// keys has probability ~1e-26. The value depends only on the bytes, never on
// the platform, so a cache directory can be shared between machines.
#include <string>

#include <nlohmann/json.hpp>

namespace bs::cmp {

// 32 lowercase hex digits.
std::string hash_hex(const std::string& bytes);
// Hash of a JSON value in canonical form: nlohmann's dump() orders object keys
// and prints doubles with round-trip precision, so equal values give equal text.
std::string hash_json(const nlohmann::json& j);

}  // namespace bs::cmp
