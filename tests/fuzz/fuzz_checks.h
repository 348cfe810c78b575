// What a successful parse promises, checked on every input the fuzzers feed in: a broken promise
// traps, so libFuzzer reports it like a crash. Errors must start with the name given to the parser.
#pragma once
#include "hair/mesh.h"
#include "hair/strand_files.h"

#include <cmath>
#include <string>

namespace fuzz {

inline void require(bool condition) {
  if (!condition) __builtin_trap();
}

inline bool isFinite(glm::dvec3 v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

inline void checkError(const std::string& error, const std::string& name) {
  require(error.rfind(name + ": ", 0) == 0 && error.size() > name.size() + 2);
}

// At least one strand, each of 2 or more finite vertices, masses (if any) shaped like the strands.
inline void checkStrands(const hair::StrandFile& file) {
  require(!file.strands.empty());
  require(file.inverseMasses.empty() || file.inverseMasses.size() == file.strands.size());
  for (size_t s = 0; s < file.strands.size(); ++s) {
    require(file.strands[s].size() >= 2);
    for (glm::dvec3 p : file.strands[s]) require(isFinite(p));
    if (!file.inverseMasses.empty()) require(file.inverseMasses[s].size() == file.strands[s].size());
  }
}

// Triangles with indices in range, finite positions and one unit normal per position.
inline void checkMesh(const hair::Mesh& mesh) {
  require(!mesh.indices.empty() && mesh.indices.size() % 3 == 0);
  require(mesh.normals.size() == mesh.positions.size());
  for (uint32_t index : mesh.indices) require(index < mesh.positions.size());
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    require(isFinite(mesh.positions[i]));
    require(std::abs(glm::length(glm::dvec3(mesh.normals[i])) - 1.0) < 1e-5);
  }
}

} // namespace fuzz
