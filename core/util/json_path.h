#pragma once
// Dotted field paths into JSON ("narrowbeam.steps", "beams.0.B_l"): one walk
// for reading and writing, used by --set (core/scene/scene.h apply_override),
// by compare's sweep (the field values of a configuration) and by its plan (a
// budget read from or written to its scene field). A path part names an
// object key, or an array index in decimal.
#include <cstddef>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace bs {

std::vector<std::string> split_path(const std::string& path);

// The value a path names, or null where it names nothing.
const nlohmann::json* json_get(const nlohmann::json& j, const std::string& path);

// Why a write was refused, and at which part (0-based) of the path.
struct JsonPathFault {
  enum Kind { None, EmptyPart, NoElement, NotContainer };
  Kind kind = None;
  size_t part = 0;  // the part that failed
  explicit operator bool() const { return kind != None; }
};

// Writes value at the path, creating missing objects on the way (as --set
// does). Refused, with j unchanged, where a part is empty, names no element
// of an array, or walks through a value that is neither object nor array;
// the fault names the first such part.
JsonPathFault json_set(nlohmann::json& j, const std::vector<std::string>& parts, nlohmann::json value);
inline bool json_set(nlohmann::json& j, const std::string& path, nlohmann::json value) {
  return !json_set(j, split_path(path), std::move(value));
}

}  // namespace bs
