#pragma once
// OBJ triangle meshes (tinyobjloader), validated: finite vertices, face
// indices in range, at least one triangle. Materials are ignored (mtllib is
// not read).
//
// Limits, checked before any parsing (InputError naming the file, and the line
// for a face): a file may hold at most kMaxObjBytes (256 MiB), and a face at
// most kMaxObjFaceVertices (1024) vertices. Triangulating one polygon costs
// time quadratic in its vertex count: one 100000-vertex face took a minute,
// 1024 vertices take milliseconds.
//
// Each file is parsed once per process: the mesh is kept by canonical path,
// device, inode, size and modification time (a changed file is read again),
// up to kMaxObjCacheBytes of meshes in all (the oldest dropped first). A
// scene that lists one file as many shapes, and the scene check followed by
// the geometry build, read it once.
#include <array>
#include <string>
#include <vector>

#include "core/util/math.h"

namespace bs {

inline constexpr long long kMaxObjBytes = 256LL << 20;
inline constexpr long long kMaxObjFaceVertices = 1024;
inline constexpr long long kMaxObjCacheBytes = 1LL << 30;

struct TriangleMesh {
  std::vector<Vec3> vertices;                  // world space (after scale, then translate)
  std::vector<std::array<unsigned, 3>> faces;  // indices into vertices
};

// Throws InputError naming the file on a missing, oversized or invalid OBJ,
// or one that is not a regular file.
TriangleMesh read_obj(const std::string& file, double scale = 1.0, const Vec3& translate = {});

}  // namespace bs
