// Triangle meshes from glTF 2.0 (`.gltf` with embedded or side-by-side buffers, and `.glb`), read
// through tinygltf into one flat triangle list with node transforms applied, and an area-weighted
// sampler that places strand roots on the surface. A head mesh is drawn as the body, grown from,
// and fitted with collision spheres. Files are untrusted input: every accessor, buffer view and
// index is range-checked and a bad file gives one error naming the file and what is wrong.
#pragma once
#include <glm/glm.hpp>

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace hair {

struct Mesh {
  std::vector<glm::vec3>
      positions; // file units, node transforms applied (whole default scene, or all root nodes if no scene)
  std::vector<glm::vec3> normals; // unit, one per position (computed from faces, area-weighted, when the file has none)
  std::vector<uint32_t> indices;  // triangle list
};

// The box of the mesh's positions: its least and greatest corner (an empty box, low above high,
// when it has none).
struct MeshBounds {
  glm::vec3 low, high;
};
MeshBounds meshBounds(const Mesh& mesh);

// The most vertices (and triangles) a loaded mesh may have after instancing; more is an error, so
// a small file that instances a mesh many times cannot exhaust memory.
constexpr uint64_t kMaxMeshVertices = uint64_t(1) << 26;

// A .glb if the data starts with "glTF", else .gltf JSON. External buffers (uri to a file) are read
// from `baseDir`; with an empty baseDir only self-contained files load.
bool parseGltf(const uint8_t* data, size_t size, const std::string& name, const std::string& baseDir, Mesh& out,
               std::string& error);
bool loadGltf(const std::string& path, Mesh& out, std::string& error);
// For tests: a .glb, or a .gltf with the buffer embedded as base64. Writes normals only if given.
bool writeGltf(const std::string& path, const Mesh& mesh, bool binary, std::string& error);

// Roots for an emitter over a mesh: `count` points spread over the triangles by area (deterministic
// from `seed`), each with the interpolated unit normal. Only triangles whose face normal has
// dot(normal, direction) >= minCos take part (minCos = -2 uses all). Empty if no triangle qualifies.
struct SurfacePoint {
  glm::dvec3 position;
  glm::dvec3 normal;
};
std::vector<SurfacePoint> sampleSurface(const Mesh& mesh, uint32_t count, uint32_t seed, glm::dvec3 direction,
                                        double minCos);

} // namespace hair
