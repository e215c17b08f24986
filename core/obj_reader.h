#pragma once
// OBJ triangle meshes (tinyobjloader), validated: finite vertices, face
// indices in range, at least one triangle. Materials are ignored.
#include <array>
#include <string>
#include <vector>

#include "math.h"

namespace bs {

struct TriangleMesh {
  std::vector<Vec3> vertices;                  // world space (after scale, then translate)
  std::vector<std::array<unsigned, 3>> faces;  // indices into vertices
};

// Throws InputError naming the file on a missing or invalid OBJ.
TriangleMesh read_obj(const std::string& file, double scale = 1.0, const Vec3& translate = {});

}  // namespace bs
