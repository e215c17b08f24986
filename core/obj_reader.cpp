#include "obj_reader.h"

#include <fmt/format.h>
#include <tiny_obj_loader.h>

#include <fstream>

#include "error.h"

namespace bs {

TriangleMesh read_obj(const std::string& file, double scale, const Vec3& translate) {
  if (!std::ifstream(file)) throw InputError(fmt::format("geometry: cannot open OBJ file '{}'", file));
  tinyobj::ObjReaderConfig cfg;
  cfg.triangulate = true;
  cfg.vertex_color = false;
  cfg.mtl_search_path = "";
  tinyobj::ObjReader reader;
  if (!reader.ParseFromFile(file, cfg))
    throw InputError(fmt::format("geometry: OBJ file '{}' is not valid: {}", file, reader.Error()));
  TriangleMesh m;
  const auto& attrib = reader.GetAttrib();
  for (size_t i = 0; i + 2 < attrib.vertices.size(); i += 3) {
    const Vec3 p{attrib.vertices[i], attrib.vertices[i + 1], attrib.vertices[i + 2]};
    if (!isfinite(p)) throw InputError(fmt::format("geometry: OBJ file '{}' has a non-finite vertex", file));
    m.vertices.push_back(p * scale + translate);
  }
  for (const auto& shape : reader.GetShapes()) {
    const auto& idx = shape.mesh.indices;
    for (size_t i = 0; i + 2 < idx.size(); i += 3) {
      std::array<unsigned, 3> tri{};
      for (int k = 0; k < 3; ++k) {
        const int vi = idx[i + k].vertex_index;
        if (vi < 0 || static_cast<size_t>(vi) >= m.vertices.size())
          throw InputError(fmt::format("geometry: OBJ file '{}' has a face index out of range", file));
        tri[k] = static_cast<unsigned>(vi);
      }
      m.faces.push_back(tri);
    }
  }
  if (m.faces.empty()) throw InputError(fmt::format("geometry: OBJ file '{}' has no triangles", file));
  return m;
}

}  // namespace bs
