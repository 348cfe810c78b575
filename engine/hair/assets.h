// Turns a scene's strand and head settings into data: the strand set (grown on the head sphere's
// cap, grown over the head mesh, or read from a .tfx/.hair file) and the head mesh (glTF), both in
// head space and placed at the head's pose at time 0.
#pragma once
#include "mesh.h"
#include "scene.h"
#include "strands.h"

#include <string>

namespace hair {

struct SceneAssets {
  StrandSet strands;
  Mesh headMesh;          // head space; empty unless the head is a mesh
};

bool loadSceneAssets(const Scene& scene, SceneAssets& assets, std::string& error);

// A path from a scene: absolute, or relative to the scene file's folder.
std::string resolvePath(const Scene& scene, const std::string& path);

} // namespace hair
