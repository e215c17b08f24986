#include "core/scene/obj_reader.h"

#include <fmt/format.h>
#include <sys/stat.h>
#include <tiny_obj_loader.h>

#include <filesystem>
#include <list>
#include <memory>
#include <mutex>
#include <streambuf>
#include <tuple>

#include "core/util/error.h"
#include "core/util/fileio.h"

namespace bs {

namespace {

// A mesh as parsed, before scale and translate.
struct ParsedMesh {
  std::vector<Vec3> vertices;
  std::vector<std::array<unsigned, 3>> faces;
  size_t bytes() const { return vertices.size() * sizeof(Vec3) + faces.size() * sizeof(faces[0]); }
};

// Refuses a face line with more than kMaxObjFaceVertices vertices, before
// tinyobjloader triangulates it. Lines and tokens are split as tinyobjloader
// splits them (\n, \r or \r\n; spaces and tabs; a NUL ends the line).
void check_face_sizes(const std::string& file, const std::string& text) {
  size_t line = 1;
  for (size_t i = 0; i < text.size();) {
    size_t end = i;
    while (end < text.size() && text[end] != '\n' && text[end] != '\r') ++end;
    size_t p = i;
    while (p < end && (text[p] == ' ' || text[p] == '\t')) ++p;
    if (p + 1 < end && text[p] == 'f' && (text[p + 1] == ' ' || text[p + 1] == '\t')) {
      long long n = 0;
      bool in_token = false;
      for (size_t q = p + 2; q < end && text[q] != '\0'; ++q) {
        const bool space = text[q] == ' ' || text[q] == '\t';
        if (!space && !in_token) ++n;
        in_token = !space;
      }
      if (n > kMaxObjFaceVertices)
        throw InputError(fmt::format("geometry: OBJ file '{}' line {}: a face of {} vertices (at most {}: split it)",
                                     file, line, n, kMaxObjFaceVertices));
    }
    if (end < text.size() && text[end] == '\r' && end + 1 < text.size() && text[end + 1] == '\n') ++end;
    i = end + 1;
    ++line;
  }
}

// tinyobjloader reads from a stream: this one reads the text in place.
struct TextBuf : std::streambuf {
  explicit TextBuf(std::string& t) { setg(t.data(), t.data(), t.data() + t.size()); }
};

ParsedMesh parse(const std::string& file, std::string text) {
  check_face_sizes(file, text);
  TextBuf buf(text);
  std::istream in(&buf);
  tinyobj::attrib_t attrib;
  std::vector<tinyobj::shape_t> shapes;
  std::vector<tinyobj::material_t> materials;
  std::string warn, err;
  if (!tinyobj::LoadObj(&attrib, &shapes, &materials, &warn, &err, &in, nullptr, true, false))
    throw InputError(fmt::format("geometry: OBJ file '{}' is not valid: {}", file, err));
  ParsedMesh m;
  for (size_t i = 0; i + 2 < attrib.vertices.size(); i += 3) {
    const Vec3 p{attrib.vertices[i], attrib.vertices[i + 1], attrib.vertices[i + 2]};
    if (!isfinite(p)) throw InputError(fmt::format("geometry: OBJ file '{}' has a non-finite vertex", file));
    m.vertices.push_back(p);
  }
  for (const auto& shape : shapes) {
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

// What identifies one version of one file.
using Key = std::tuple<std::string, dev_t, ino_t, off_t, long long, long long>;

class Cache {
 public:
  std::shared_ptr<const ParsedMesh> get(const std::string& file) {
    try {
      check_regular_input(file);
    } catch (const InputError&) {
      throw InputError(fmt::format("geometry: cannot open OBJ file '{}' (not a regular file)", file));
    }
    struct stat st {};
    if (::stat(file.c_str(), &st) != 0) throw InputError(fmt::format("geometry: cannot open OBJ file '{}'", file));
    if (st.st_size > kMaxObjBytes)
      throw InputError(fmt::format("geometry: OBJ file '{}' is {} MiB, larger than the {} MiB allowed", file,
                                   st.st_size >> 20, kMaxObjBytes >> 20));
    std::error_code ec;
    const std::string canon = std::filesystem::canonical(file, ec).string();
    const Key key{ec ? file : canon, st.st_dev, st.st_ino, st.st_size, st.st_mtim.tv_sec, st.st_mtim.tv_nsec};
    const std::lock_guard<std::mutex> lock(mutex_);
    for (const auto& [k, m] : entries_)
      if (k == key) return m;
    std::string text;
    try {
      text = read_text_file(file);
    } catch (const InputError&) {
      throw InputError(fmt::format("geometry: cannot open OBJ file '{}'", file));
    }
    // The file may have grown since the stat: the limit is on what was read.
    if (static_cast<long long>(text.size()) > kMaxObjBytes)
      throw InputError(fmt::format("geometry: OBJ file '{}' is larger than the {} MiB allowed", file, kMaxObjBytes >> 20));
    auto m = std::make_shared<const ParsedMesh>(parse(file, std::move(text)));
    entries_.emplace_back(key, m);
    bytes_ += m->bytes();
    while (entries_.size() > 1 && bytes_ > static_cast<size_t>(kMaxObjCacheBytes)) {
      bytes_ -= entries_.front().second->bytes();
      entries_.pop_front();
    }
    return m;
  }

 private:
  std::mutex mutex_;
  std::list<std::pair<Key, std::shared_ptr<const ParsedMesh>>> entries_;  // oldest first
  size_t bytes_ = 0;
};

Cache& cache() {
  static Cache c;
  return c;
}

}  // namespace

TriangleMesh read_obj(const std::string& file, double scale, const Vec3& translate) {
  const std::shared_ptr<const ParsedMesh> m = cache().get(file);
  TriangleMesh out;
  out.vertices.reserve(m->vertices.size());
  for (const Vec3& p : m->vertices) out.vertices.push_back(p * scale + translate);
  out.faces = m->faces;
  return out;
}

}  // namespace bs
