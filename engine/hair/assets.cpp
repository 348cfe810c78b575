// Scene assets: emitters and loaders brought into head space.
#include "assets.h"

#include "strand_files.h"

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
    addStrand(set, points, head);
  }
  return true;
}

bool readStrandFile(const Scene& scene, StrandSet& set, std::string& error) {
  StrandFile file;
  if (!loadStrandFile(resolvePath(scene, scene.strands.file), file, error)) return false;
  glm::dmat4 place = transformMatrix(scene.strands.transform);
  glm::dmat4 head = simulationTransform(scene, 0.0);
  std::vector<glm::dvec3> points;
  for (const std::vector<glm::dvec3>& strand : file.strands) {
    points.clear();
    for (const glm::dvec3& p : strand)
      points.push_back(glm::dvec3(place * glm::dvec4(p, 1.0)));
    addStrand(set, points, head);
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
