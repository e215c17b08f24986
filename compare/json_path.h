#pragma once
// Dotted field paths into JSON ("narrowbeam.steps", "beams.0.B_l"): one walk
// for reading and writing, used by the sweep (field values of a
// configuration) and the plan (a budget read from or written to its scene
// field). A path part names an object key, or an array index in decimal.
// core's apply_override (core/scene/scene.cpp) still walks its own copy, with the
// medium-form rule before it; it would use set() if this moved into core.
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace bs::cmp {

std::vector<std::string> split_path(const std::string& path);

// The value a path names, or null where it names nothing.
const nlohmann::json* json_get(const nlohmann::json& j, const std::string& path);

// Writes value at path, creating missing objects on the way (as --set does);
// false, and j unchanged, where a part names no element of an array or walks
// through a value that is neither object nor array.
bool json_set(nlohmann::json& j, const std::string& path, nlohmann::json value);

}  // namespace bs::cmp
