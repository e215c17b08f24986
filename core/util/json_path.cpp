#include "core/util/json_path.h"

#include <cstdlib>

namespace bs {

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

JsonPathFault json_set(json& j, const std::vector<std::string>& parts, json value) {
  // Check the whole walk first, so that a refused path leaves j as it was.
  const json* probe = &j;  // null once the walk leaves what exists: the rest is created
  for (size_t k = 0; k < parts.size(); ++k) {
    if (parts[k].empty()) return {JsonPathFault::EmptyPart, k};
    if (!probe) continue;
    if (probe->is_array()) {
      const size_t i = array_index(*probe, parts[k]);
      if (i == std::string::npos) return {JsonPathFault::NoElement, k};
      probe = &(*probe)[i];
    } else if (probe->is_object()) {
      const auto it = probe->find(parts[k]);
      probe = it == probe->end() ? nullptr : &*it;
    } else {
      return {JsonPathFault::NotContainer, k};
    }
  }
  json* node = &j;
  for (const auto& part : parts)
    node = node->is_array() ? &(*node)[array_index(*node, part)] : &(*node)[part];
  *node = std::move(value);
  return {};
}

}  // namespace bs
