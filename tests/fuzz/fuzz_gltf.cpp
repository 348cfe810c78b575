// libFuzzer target: arbitrary bytes as a .glb or .gltf (see tests/fuzz/CMakeLists.txt). No base
// directory is given, so nothing outside the input is read. A mesh that loads is also sampled.
#include "fuzz_checks.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  hair::Mesh mesh;
  std::string error;
  if (!hair::parseGltf(data, size, "fuzz.gltf", "", mesh, error)) {
    fuzz::checkError(error, "fuzz.gltf");
    return 0;
  }
  fuzz::checkMesh(mesh);
  for (const hair::SurfacePoint& point : hair::sampleSurface(mesh, 8, uint32_t(size), {0, 1, 0}, -2.0)) {
    fuzz::require(fuzz::isFinite(point.position));
    fuzz::require(std::abs(glm::length(point.normal) - 1.0) < 1e-9);
  }
  return 0;
}
