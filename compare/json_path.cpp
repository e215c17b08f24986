#include "json_path.h"

#include <cstdlib>

namespace bs::cmp {

using nlohmann::json;

std::vector<std::string> split_path(const std::string& path) {
  std::vector<std::string> parts;
  for (size_t a = 0;;) {
    const size_t b = path.find('.', a);
    parts.push_back(path.substr(a, b == std::string::npos ? std::string::npos : b - a));
    if (b == std::string::npos) return parts;
    a = b + 1;
  }
}

namespace {

// Array element `part` of node, or npos when part is not an index in range.
size_t array_index(const json& node, const std::string& part) {
  char* end = nullptr;
  const unsigned long i = std::strtoul(part.c_str(), &end, 10);
  return (*end == '\0' && i < node.size()) ? static_cast<size_t>(i) : std::string::npos;
}

}  // namespace

const json* json_get(const json& j, const std::string& path) {
  const json* node = &j;
  for (const auto& part : split_path(path)) {
    if (node->is_object()) {
      const auto it = node->find(part);
      if (it == node->end()) return nullptr;
      node = &*it;
    } else if (node->is_array()) {
      const size_t i = array_index(*node, part);
      if (i == std::string::npos) return nullptr;
      node = &(*node)[i];
    } else {
      return nullptr;
    }
  }
  return node;
}

bool json_set(json& j, const std::string& path, json value) {
  const std::vector<std::string> parts = split_path(path);
  // Check the walk first, so that a refused path leaves j as it was.
  const json* probe = &j;
  for (size_t k = 0; k < parts.size() && probe; ++k) {
    if (probe->is_array()) {
      const size_t i = array_index(*probe, parts[k]);
      if (i == std::string::npos) return false;
      probe = &(*probe)[i];
    } else if (probe->is_object()) {
      const auto it = probe->find(parts[k]);
      probe = it == probe->end() ? nullptr : &*it;  // the rest is created
    } else {
      return false;
    }
  }
  json* node = &j;
  for (const auto& part : parts)
    node = node->is_array() ? &(*node)[array_index(*node, part)] : &(*node)[part];
  *node = std::move(value);
  return true;
}

}  // namespace bs::cmp
