// Scene assets: emitters and loaders brought into head space.
#include "assets.h"

#include "strand_files.h"

#include <algorithm>
#include <charconv>

namespace hair {
namespace {

// An error in a scene's fields starts with the scene file's name, as the scene reader's do.
std::string sceneError(const Scene& scene, const std::string& message) {
  return scene.file.empty() ? message : scene.file + ": " + message;
}

// A number as a scene file would spell it: the shortest text that reads back as the same double
// (72, not 72.000000).
std::string numberText(double value) {
  char text[32];
  return std::string(text, std::to_chars(text, text + sizeof text, value).ptr);
}

void transformMesh(Mesh& mesh, const glm::dmat4& matrix) {
  glm::dmat3 normalMatrix = glm::transpose(glm::inverse(glm::dmat3(matrix)));
  for (glm::vec3& p : mesh.positions)
    p = glm::vec3(matrix * glm::dvec4(glm::dvec3(p), 1.0));
  for (glm::vec3& n : mesh.normals)
    n = glm::vec3(glm::normalize(normalMatrix * glm::dvec3(n)));
}

bool growOverMesh(const Scene& scene, const Mesh& mesh, StrandSet& set, std::string& error) {
  const StrandSettings& settings = scene.strands;
  if (mesh.indices.empty()) { // only a mesh head is loaded, and a glTF with no triangles is refused
    error = sceneError(scene, "strands.source: \"mesh\" grows strands over the head mesh, but head.shape is not "
                              "\"mesh\"");
    return false;
  }
  double minCos = std::cos(glm::radians(settings.regionAngleDegrees));
  std::vector<SurfacePoint> roots =
      sampleSurface(mesh, settings.count, settings.seed, glm::normalize(settings.regionAxis), minCos);
  if (roots.empty()) {
    error = sceneError(scene, "strands.region: no head-mesh triangle faces within " +
                                  numberText(settings.regionAngleDegrees) + " degrees of the region axis");
    return false;
  }
  glm::dmat4 head = simulationTransform(scene, 0.0);
  double segment = settings.lengthMeters / (settings.particlesPerStrand - 1);
  std::vector<glm::dvec3> points(settings.particlesPerStrand);
  for (const SurfacePoint& root : roots) {
    for (uint32_t i = 0; i < points.size(); ++i)
      points[i] = root.position + root.normal * (segment * i);
    addStrand(set, points, head, settings.pinned);
  }
  return true;
}

// How many particles of a file's strand are pinned: the scene's strands.pinned (the root at least,
// whatever its inverse mass), and the vertices right after those with inverse mass 0 (.tfx; a .hair
// file has none, and its particles are of unit mass). A pin after a free vertex is refused:
// follow-the-leader could not hold the free vertex at its length from both neighbours, so every
// solver keeps pins to a prefix.
bool pinnedPrefix(const std::string& path, const StrandFile& file, size_t strand, uint32_t atLeast, uint32_t& count,
                  std::string& error) {
  count = std::max<uint32_t>(atLeast, 1);
  if (file.inverseMasses.empty()) return true;
  const std::vector<float>& masses = file.inverseMasses[strand];
  while (count < masses.size() && masses[count] == 0.0f)
    ++count;
  for (size_t vertex = count; vertex < masses.size(); ++vertex)
    if (masses[vertex] == 0.0f) {
      error = path + ": strand " + std::to_string(strand) + ", vertex " + std::to_string(vertex) +
              ": pinned (inverse mass w = 0) after the free vertex " + std::to_string(count) +
              "; a strand may pin only its root and the vertices right after it";
      return false;
    }
  return true;
}

bool readStrandFile(const Scene& scene, StrandSet& set, std::string& error) {
  StrandFile file;
  std::string path = resolvePath(scene, scene.strands.file);
  if (!loadStrandFile(path, file, error)) return false;
  glm::dmat4 place = transformMatrix(scene.strands.transform);
  glm::dmat4 head = simulationTransform(scene, 0.0);
  std::vector<glm::dvec3> points;
  for (size_t strand = 0; strand < file.strands.size(); ++strand) {
    uint32_t pinned;
    if (!pinnedPrefix(path, file, strand, scene.strands.pinned, pinned, error)) return false;
    points.clear();
    for (const glm::dvec3& p : file.strands[strand])
      points.push_back(glm::dvec3(place * glm::dvec4(p, 1.0)));
    addStrand(set, points, head, pinned);
    const gpu::Strand& added = set.strands.back();
    if (!file.inverseMasses.empty()) // PBD and XPBD weigh the free particles by it (none is 0: pinnedPrefix)
      for (uint32_t i = added.pinnedCount; i < added.particleCount; ++i)
        set.positions[added.firstParticle + i].w = file.inverseMasses[strand][i];
  }
  return true;
}

} // namespace

std::string resolvePath(const Scene& scene, const std::string& path) {
  if (path.empty() || path[0] == '/' || scene.directory.empty()) return path;
  return scene.directory + "/" + path;
}

bool loadSceneAssets(const Scene& scene, SceneAssets& assets, std::string& error) {
  assets = SceneAssets{};
  if (scene.head.shape == HeadShape::Mesh) {
    if (!loadGltf(resolvePath(scene, scene.head.mesh), assets.headMesh, error)) return false;
    transformMesh(assets.headMesh, transformMatrix(scene.head.transform));
  }
  switch (scene.strands.source) {
  case StrandSource::Cap:
    assets.strands = growSphereCap(scene.strands, scene.head.radiusMeters, simulationTransform(scene, 0.0));
    return true;
  case StrandSource::Mesh: return growOverMesh(scene, assets.headMesh, assets.strands, error);
  case StrandSource::File: return readStrandFile(scene, assets.strands, error);
  }
  return false;
}

} // namespace hair
