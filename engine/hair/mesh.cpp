// glTF 2.0 meshes through tinygltf, flattened into one triangle list in the file's units, and an
// area-weighted surface sampler for strand roots. tinygltf parses the JSON and buffers; everything
// it hands back is treated as untrusted: a GLB's chunk layout is checked before tinygltf sees it
// (tinygltf 2.7 trusts the BIN chunk's length), and every accessor, buffer view, index and node
// reference is range-checked here, in 64-bit arithmetic, before any read. Images are never decoded
// and external files are read only from the file's own directory, with no shell-style expansion.
#define TINYGLTF_IMPLEMENTATION
#define TINYGLTF_NO_STB_IMAGE
#define TINYGLTF_NO_STB_IMAGE_WRITE
#define TINYGLTF_NO_EXTERNAL_IMAGE
#include "mesh.h"

#include "strand_files.h"

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/gtc/type_ptr.hpp>
#include <nlohmann/json.hpp>
#include <tiny_gltf.h> // Debian's copy includes <nlohmann/json.hpp> itself

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <sstream>

namespace hair {
namespace {

bool fail(std::string& error, const std::string& name, const std::string& message) {
  error = name + ": " + message;
  return false;
}

bool isFinite(glm::dvec3 v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

uint32_t readU32(const uint8_t* bytes) {
  uint32_t value;
  std::memcpy(&value, bytes, sizeof value);
  return value;
}

// ---- Loading through tinygltf ----

// Walks the GLB container: 12-byte header, a JSON chunk, optionally a BIN chunk, each inside the
// file. tinygltf 2.7 reads the BIN chunk up to 8 bytes past what it checks, so this must pass first.
bool checkGlbContainer(const uint8_t* data, size_t size, const std::string& name, std::string& error) {
  if (size < 20)
    return fail(error, name,
                "glb: the file is " + std::to_string(size) + " bytes, too short for a GLB header and chunk");
  uint32_t version = readU32(data + 4), length = readU32(data + 8);
  if (version != 2) return fail(error, name, "glb: version " + std::to_string(version) + " (only glTF 2 is supported)");
  if (length > size)
    return fail(error, name,
                "glb: the header's length " + std::to_string(length) + " is more than the file's " +
                    std::to_string(size) + " bytes (truncated?)");
  uint64_t offset = 12;
  for (int chunk = 0; offset < length; ++chunk) {
    if (length - offset < 8)
      return fail(error, name,
                  "glb: chunk " + std::to_string(chunk) + " at byte offset " + std::to_string(offset) +
                      ": its 8-byte header runs past the end of the file");
    uint64_t chunkLength = readU32(data + offset);
    uint32_t chunkType = readU32(data + offset + 4);
    if (chunkLength > length - offset - 8)
      return fail(error, name,
                  "glb: chunk " + std::to_string(chunk) + " at byte offset " + std::to_string(offset) + ": length " +
                      std::to_string(chunkLength) + " runs past the end of the file (" + std::to_string(length) +
                      " bytes)");
    if (chunk == 0 && chunkType != 0x4E4F534A) // "JSON"
      return fail(error, name, "glb: the first chunk (byte offset 12) is not JSON");
    offset += 8 + chunkLength;
  }
  return true;
}

// Filesystem callbacks: no wordexp expansion of URIs, and nothing read outside the base directory.
bool fileInsideBaseDir(const std::string& path, void* baseDirPointer) {
  const std::string& baseDir = *static_cast<const std::string*>(baseDirPointer);
  if (baseDir.empty()) return false;
  std::filesystem::path relative = std::filesystem::path(path).lexically_normal().lexically_relative(
      std::filesystem::path(baseDir).lexically_normal());
  if (relative.empty() || *relative.begin() == "..") return false; // "../x" or an unrelated path
  std::error_code ignored;
  return std::filesystem::is_regular_file(path, ignored);
}

std::string unexpandedPath(const std::string& path, void*) {
  return path;
}

bool readExternalFile(std::vector<unsigned char>* out, std::string* err, const std::string& path, void*) {
  std::string error;
  if (readFileBytes(path, *out, error)) return true;
  *err = error;
  return false;
}

bool refuseWrite(std::string* err, const std::string&, const std::vector<unsigned char>&, void*) {
  *err = "writing is not supported";
  return false;
}

// Images are never needed; accept them undecoded.
bool skipImage(tinygltf::Image*, const int, std::string*, std::string*, int, int, const unsigned char*, int, void*) {
  return true;
}

// tinygltf's messages end in newlines and may hold several; join them into one line.
std::string oneLine(std::string text) {
  std::replace(text.begin(), text.end(), '\n', ' ');
  while (!text.empty() && text.back() == ' ')
    text.pop_back();
  return text.empty() ? "(no message)" : text;
}

bool loadModel(const uint8_t* data, size_t size, bool binary, std::string baseDir, const std::string& name,
               tinygltf::Model& model, std::string& error) {
  tinygltf::TinyGLTF loader;
  loader.SetImageLoader(&skipImage, nullptr);
  loader.SetFsCallbacks({&fileInsideBaseDir, &unexpandedPath, &readExternalFile, &refuseWrite, &baseDir});
  std::string err, warn;
  bool loaded = false;
  try {
    loaded = binary ? loader.LoadBinaryFromMemory(&model, &err, &warn, data, unsigned(size), baseDir)
                    : loader.LoadASCIIFromString(&model, &err, &warn, reinterpret_cast<const char*>(data),
                                                 unsigned(size), baseDir);
  } catch (const std::exception& exception) { // tinygltf lets some std::out_of_range escape
    err = exception.what();
    loaded = false;
  }
  if (loaded) return true;
  std::string message = "glTF: " + oneLine(err);
  if (baseDir.empty() && err.find("File not found") != std::string::npos)
    message += " (external files are read only when the file is loaded from a directory)";
  return fail(error, name, message);
}

// ---- Reading accessors ----

// Where an accessor's elements lie in its buffer, after every range check.
struct ElementSpan {
  const uint8_t* first = nullptr;
  uint64_t stride = 0;
  uint64_t count = 0;
};

bool checkBufferView(const tinygltf::Model& model, const tinygltf::Accessor& accessor, const std::string& label,
                     const std::string& name, std::string& error) {
  if (accessor.sparse.isSparse) return fail(error, name, label + ": sparse accessors are not supported");
  if (accessor.bufferView < 0 || size_t(accessor.bufferView) >= model.bufferViews.size())
    return fail(error, name,
                label + ": bufferView " + std::to_string(accessor.bufferView) + " is out of range (" +
                    std::to_string(model.bufferViews.size()) + " buffer views)");
  const tinygltf::BufferView& view = model.bufferViews[size_t(accessor.bufferView)];
  if (view.buffer < 0 || size_t(view.buffer) >= model.buffers.size())
    return fail(error, name,
                label + ": buffer view " + std::to_string(accessor.bufferView) + " names buffer " +
                    std::to_string(view.buffer) + ", out of range (" + std::to_string(model.buffers.size()) +
                    " buffers)");
  uint64_t bufferBytes = model.buffers[size_t(view.buffer)].data.size();
  if (view.byteOffset > bufferBytes || view.byteLength > bufferBytes - view.byteOffset)
    return fail(error, name,
                label + ": buffer view " + std::to_string(accessor.bufferView) + " (" +
                    std::to_string(view.byteLength) + " bytes from byte " + std::to_string(view.byteOffset) +
                    ") runs past the end of buffer " + std::to_string(view.buffer) + " (" +
                    std::to_string(bufferBytes) + " bytes)");
  return true;
}

bool elementSpan(const tinygltf::Model& model, int accessorIndex, uint64_t elementBytes, const std::string& label,
                 const std::string& name, ElementSpan& span, std::string& error) {
  const tinygltf::Accessor& accessor = model.accessors[size_t(accessorIndex)];
  if (!checkBufferView(model, accessor, label, name, error)) return false;
  const tinygltf::BufferView& view = model.bufferViews[size_t(accessor.bufferView)];
  span.stride = view.byteStride ? view.byteStride : elementBytes;
  span.count = accessor.count;
  if (span.stride < elementBytes)
    return fail(error, name,
                label + ": byteStride " + std::to_string(span.stride) + " is less than the element size " +
                    std::to_string(elementBytes));
  uint64_t available = accessor.byteOffset <= view.byteLength ? view.byteLength - accessor.byteOffset : 0;
  bool fits =
      span.count == 0 || (available >= elementBytes && span.count - 1 <= (available - elementBytes) / span.stride);
  if (!fits || accessor.byteOffset > view.byteLength)
    return fail(error, name,
                label + ": " + std::to_string(span.count) + " elements of " + std::to_string(elementBytes) +
                    " bytes (stride " + std::to_string(span.stride) + ") from byte " +
                    std::to_string(accessor.byteOffset) + " run past the end of buffer view " +
                    std::to_string(accessor.bufferView) + " (" + std::to_string(view.byteLength) + " bytes)");
  span.first = model.buffers[size_t(view.buffer)].data.data() + view.byteOffset + accessor.byteOffset;
  return true;
}

bool accessorInRange(const tinygltf::Model& model, int accessorIndex, const std::string& label, const std::string& name,
                     std::string& error) {
  if (accessorIndex >= 0 && size_t(accessorIndex) < model.accessors.size()) return true;
  return fail(error, name,
              label + ": accessor " + std::to_string(accessorIndex) + " is out of range (" +
                  std::to_string(model.accessors.size()) + " accessors)");
}

// A float VEC3 attribute (POSITION, NORMAL), every element finite.
bool readVec3Attribute(const tinygltf::Model& model, int accessorIndex, const std::string& label,
                       const std::string& name, std::vector<glm::dvec3>& values, std::string& error) {
  if (!accessorInRange(model, accessorIndex, label, name, error)) return false;
  const tinygltf::Accessor& accessor = model.accessors[size_t(accessorIndex)];
  if (accessor.componentType != TINYGLTF_COMPONENT_TYPE_FLOAT || accessor.type != TINYGLTF_TYPE_VEC3)
    return fail(error, name,
                label + ": must be float VEC3 (componentType " + std::to_string(accessor.componentType) + ", type " +
                    std::to_string(accessor.type) + ")");
  ElementSpan span;
  if (!elementSpan(model, accessorIndex, 12, label, name, span, error)) return false;
  if (span.count > kMaxMeshVertices)
    return fail(error, name, label + ": " + std::to_string(span.count) + " elements is more than the limit");
  values.resize(span.count);
  for (uint64_t i = 0; i < span.count; ++i) {
    float xyz[3];
    std::memcpy(xyz, span.first + i * span.stride, sizeof xyz);
    values[i] = glm::dvec3(xyz[0], xyz[1], xyz[2]);
    if (!isFinite(values[i])) return fail(error, name, label + ": element " + std::to_string(i) + " is not finite");
  }
  return true;
}

// Triangle-list indices of a primitive (0..n-1 when it has none), each checked against vertexCount.
bool readIndices(const tinygltf::Model& model, int accessorIndex, uint64_t vertexCount, const std::string& label,
                 const std::string& name, std::vector<uint32_t>& indices, std::string& error) {
  if (accessorIndex == -1) {
    if (vertexCount % 3 != 0)
      return fail(error, name,
                  label + ": " + std::to_string(vertexCount) + " vertices without indices is not a multiple of 3");
    indices.resize(vertexCount);
    for (uint64_t i = 0; i < vertexCount; ++i)
      indices[i] = uint32_t(i);
    return true;
  }
  std::string what = label + " indices";
  if (!accessorInRange(model, accessorIndex, what, name, error)) return false;
  const tinygltf::Accessor& accessor = model.accessors[size_t(accessorIndex)];
  int type = accessor.componentType;
  uint64_t bytes = type == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE    ? 1
                   : type == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT ? 2
                   : type == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT   ? 4
                                                                    : 0;
  if (bytes == 0 || accessor.type != TINYGLTF_TYPE_SCALAR)
    return fail(error, name,
                what + ": must be unsigned byte, short or int scalars (componentType " + std::to_string(type) + ")");
  ElementSpan span;
  if (!elementSpan(model, accessorIndex, bytes, what, name, span, error)) return false;
  if (span.count % 3 != 0)
    return fail(error, name, what + ": " + std::to_string(span.count) + " indices is not a multiple of 3");
  indices.resize(span.count);
  for (uint64_t i = 0; i < span.count; ++i) {
    uint32_t index = 0;
    std::memcpy(&index, span.first + i * span.stride, bytes); // little-endian: the low bytes come first
    if (index >= vertexCount)
      return fail(error, name,
                  what + ": index " + std::to_string(index) + " at position " + std::to_string(i) +
                      " is out of range (the primitive has " + std::to_string(vertexCount) + " vertices)");
    indices[i] = index;
  }
  return true;
}

// ---- Flattening the scene ----

glm::dmat4 nodeTransform(const tinygltf::Node& node) {
  if (node.matrix.size() == 16) return glm::make_mat4(node.matrix.data()); // both column-major
  glm::dmat4 transform(1.0);
  if (node.translation.size() == 3)
    transform = glm::translate(transform, glm::dvec3(node.translation[0], node.translation[1], node.translation[2]));
  if (node.rotation.size() == 4) {
    glm::dquat rotation(node.rotation[3], node.rotation[0], node.rotation[1], node.rotation[2]); // w, x, y, z
    double length = glm::length(rotation);
    if (std::isfinite(length) && length > 0.0) transform *= glm::mat4_cast(rotation / length);
  }
  if (node.scale.size() == 3)
    transform = glm::scale(transform, glm::dvec3(node.scale[0], node.scale[1], node.scale[2]));
  return transform;
}

// Area-weighted vertex normals of the triangles in [firstIndex, end), for the vertices they use.
// A mirroring transform reverses the winding, so `flip` turns the normals back outward.
void faceNormals(const Mesh& mesh, size_t firstVertex, size_t firstIndex, bool flip, std::vector<glm::dvec3>& normals) {
  for (size_t i = firstIndex; i + 2 < mesh.indices.size(); i += 3) {
    glm::dvec3 a = mesh.positions[mesh.indices[i]], b = mesh.positions[mesh.indices[i + 1]],
               c = mesh.positions[mesh.indices[i + 2]];
    glm::dvec3 weighted = glm::cross(b - a, c - a) * (flip ? -1.0 : 1.0); // length = twice the area
    for (int corner = 0; corner < 3; ++corner)
      normals[mesh.indices[i + corner] - firstVertex] += weighted;
  }
}

glm::dvec3 unitOr(glm::dvec3 v, glm::dvec3 fallback) {
  double length = glm::length(v);
  return std::isfinite(length) && length > 1e-30 ? v / length : fallback;
}

struct Primitive {
  std::vector<glm::dvec3> positions, normals;
  std::vector<uint32_t> indices;
};

bool readPrimitive(const tinygltf::Model& model, const tinygltf::Primitive& source, const std::string& label,
                   const std::string& name, Primitive& primitive, std::string& error) {
  if (source.mode != -1 && source.mode != TINYGLTF_MODE_TRIANGLES)
    return fail(error, name,
                label + ": mode " + std::to_string(source.mode) +
                    " is not TRIANGLES (4); only triangle lists are supported");
  auto position = source.attributes.find("POSITION");
  if (position == source.attributes.end()) return fail(error, name, label + ": has no POSITION attribute");
  if (!readVec3Attribute(model, position->second, label + " POSITION", name, primitive.positions, error)) return false;
  auto normal = source.attributes.find("NORMAL");
  if (normal != source.attributes.end()) {
    if (!readVec3Attribute(model, normal->second, label + " NORMAL", name, primitive.normals, error)) return false;
    if (primitive.normals.size() != primitive.positions.size())
      return fail(error, name,
                  label + ": NORMAL has " + std::to_string(primitive.normals.size()) + " elements, POSITION has " +
                      std::to_string(primitive.positions.size()));
  }
  return readIndices(model, source.indices, primitive.positions.size(), label, name, primitive.indices, error);
}

// Appends a primitive under `transform`: positions moved, normals by the inverse transpose (or from
// the faces where the file has none or they degenerate), indices offset to the mesh's vertices.
bool appendPrimitive(const Primitive& primitive, const glm::dmat4& transform, const std::string& label,
                     const std::string& name, Mesh& mesh, std::string& error) {
  if (mesh.positions.size() + primitive.positions.size() > kMaxMeshVertices ||
      mesh.indices.size() + primitive.indices.size() > 3 * kMaxMeshVertices)
    return fail(error, name,
                label + ": the mesh would have more than the limit of " + std::to_string(kMaxMeshVertices) +
                    " vertices");
  size_t firstVertex = mesh.positions.size(), firstIndex = mesh.indices.size();
  for (size_t i = 0; i < primitive.positions.size(); ++i) {
    glm::vec3 moved = glm::vec3(transform * glm::dvec4(primitive.positions[i], 1.0));
    if (!isFinite(moved))
      return fail(error, name, label + ": vertex " + std::to_string(i) + " is not finite after the node transform");
    mesh.positions.push_back(moved);
  }
  for (uint32_t index : primitive.indices)
    mesh.indices.push_back(uint32_t(firstVertex) + index);
  glm::dmat3 linear(transform);
  std::vector<glm::dvec3> fromFaces(primitive.positions.size(), glm::dvec3(0.0));
  faceNormals(mesh, firstVertex, firstIndex, glm::determinant(linear) < 0.0, fromFaces);
  glm::dmat3 normalMatrix = glm::transpose(glm::inverse(linear));
  for (size_t i = 0; i < primitive.positions.size(); ++i) {
    // A vertex on no triangle, or only on degenerate ones, has no direction to offer: +z.
    glm::dvec3 faceNormal = unitOr(fromFaces[i], glm::dvec3(0.0, 0.0, 1.0));
    glm::dvec3 normal =
        primitive.normals.empty() ? faceNormal : unitOr(normalMatrix * primitive.normals[i], faceNormal);
    mesh.normals.push_back(glm::vec3(normal));
  }
  return true;
}

bool appendMesh(const tinygltf::Model& model, int meshIndex, const glm::dmat4& transform, const std::string& name,
                Mesh& mesh, std::string& error) {
  if (meshIndex < 0 || size_t(meshIndex) >= model.meshes.size())
    return fail(error, name,
                "mesh " + std::to_string(meshIndex) + " is out of range (" + std::to_string(model.meshes.size()) +
                    " meshes)");
  const tinygltf::Mesh& source = model.meshes[size_t(meshIndex)];
  for (size_t p = 0; p < source.primitives.size(); ++p) {
    std::string label =
        "mesh " + std::to_string(meshIndex) + " (\"" + source.name + "\") primitive " + std::to_string(p);
    Primitive primitive;
    if (!readPrimitive(model, source.primitives[p], label, name, primitive, error) ||
        !appendPrimitive(primitive, transform, label, name, mesh, error))
      return false;
  }
  return true;
}

// The nodes to draw: the default scene's, or every node that is no node's child.
bool rootNodes(const tinygltf::Model& model, const std::string& name, std::vector<int>& roots, std::string& error) {
  if (model.defaultScene >= 0) {
    if (size_t(model.defaultScene) >= model.scenes.size())
      return fail(error, name,
                  "default scene " + std::to_string(model.defaultScene) + " is out of range (" +
                      std::to_string(model.scenes.size()) + " scenes)");
    roots = model.scenes[size_t(model.defaultScene)].nodes;
    return true;
  }
  std::vector<bool> isChild(model.nodes.size(), false);
  for (const tinygltf::Node& node : model.nodes)
    for (int child : node.children)
      if (child >= 0 && size_t(child) < model.nodes.size()) isChild[size_t(child)] = true;
  for (size_t node = 0; node < model.nodes.size(); ++node)
    if (!isChild[node]) roots.push_back(int(node));
  return true;
}

// Depth-first over the node tree with an explicit stack (a deep chain must not overflow ours); a
// node met twice means a cycle or a shared child, which glTF forbids.
bool flattenScene(const tinygltf::Model& model, const std::string& name, Mesh& mesh, std::string& error) {
  std::vector<int> roots;
  if (!rootNodes(model, name, roots, error)) return false;
  std::vector<std::pair<int, glm::dmat4>> pending;
  for (auto root = roots.rbegin(); root != roots.rend(); ++root)
    pending.push_back({*root, glm::dmat4(1.0)});
  std::vector<bool> visited(model.nodes.size(), false);
  while (!pending.empty()) {
    auto [index, parent] = pending.back();
    pending.pop_back();
    if (index < 0 || size_t(index) >= model.nodes.size())
      return fail(error, name,
                  "node " + std::to_string(index) + " is out of range (" + std::to_string(model.nodes.size()) +
                      " nodes)");
    if (visited[size_t(index)])
      return fail(error, name,
                  "node " + std::to_string(index) + " is reached twice (the node hierarchy must be a tree)");
    visited[size_t(index)] = true;
    const tinygltf::Node& node = model.nodes[size_t(index)];
    if (!node.matrix.empty() && node.matrix.size() != 16)
      return fail(error, name,
                  "node " + std::to_string(index) + ": matrix has " + std::to_string(node.matrix.size()) +
                      " numbers, not 16");
    glm::dmat4 transform = parent * nodeTransform(node);
    if (node.mesh != -1 && !appendMesh(model, node.mesh, transform, name, mesh, error)) return false;
    for (auto child = node.children.rbegin(); child != node.children.rend(); ++child)
      pending.push_back({*child, transform});
  }
  return true;
}

// ---- Writing (tests) ----

std::string base64(const std::vector<uint8_t>& bytes) {
  static const char digits[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string text;
  for (size_t i = 0; i < bytes.size(); i += 3) {
    uint32_t group = uint32_t(bytes[i]) << 16;
    if (i + 1 < bytes.size()) group |= uint32_t(bytes[i + 1]) << 8;
    if (i + 2 < bytes.size()) group |= bytes[i + 2];
    text += digits[(group >> 18) & 63];
    text += digits[(group >> 12) & 63];
    text += i + 1 < bytes.size() ? digits[(group >> 6) & 63] : '=';
    text += i + 2 < bytes.size() ? digits[group & 63] : '=';
  }
  return text;
}

template <typename T> void appendRaw(std::vector<uint8_t>& bytes, const std::vector<T>& values) {
  size_t at = bytes.size();
  bytes.resize(at + values.size() * sizeof(T));
  if (!values.empty()) std::memcpy(bytes.data() + at, values.data(), values.size() * sizeof(T));
}

// The glTF JSON for one node, one mesh, one primitive, over one buffer holding positions, normals
// (when given) and uint32 indices back to back.
nlohmann::json meshDocument(const Mesh& mesh, size_t bufferBytes) {
  using nlohmann::json;
  auto [low, high] = meshBounds(mesh);
  json views = json::array(), accessors = json::array(), attributes = json::object();
  auto addAccessor = [&](size_t offset, size_t length, int target, int componentType, size_t count, const char* type) {
    views.push_back({{"buffer", 0}, {"byteOffset", offset}, {"byteLength", length}, {"target", target}});
    accessors.push_back(
        {{"bufferView", views.size() - 1}, {"componentType", componentType}, {"count", count}, {"type", type}});
    return accessors.size() - 1;
  };
  size_t positionBytes = mesh.positions.size() * 12, normalBytes = mesh.normals.size() * 12;
  attributes["POSITION"] = addAccessor(0, positionBytes, 34962, 5126, mesh.positions.size(), "VEC3");
  accessors.back()["min"] = json::array({low.x, low.y, low.z}); // required on POSITION
  accessors.back()["max"] = json::array({high.x, high.y, high.z});
  if (!mesh.normals.empty())
    attributes["NORMAL"] = addAccessor(positionBytes, normalBytes, 34962, 5126, mesh.normals.size(), "VEC3");
  size_t indices =
      addAccessor(positionBytes + normalBytes, mesh.indices.size() * 4, 34963, 5125, mesh.indices.size(), "SCALAR");
  json primitive = {{"attributes", attributes}, {"indices", indices}, {"mode", 4}};
  json document = json::object();
  document["asset"] = {{"version", "2.0"}, {"generator", "Strands writeGltf"}};
  document["scene"] = 0;
  document["scenes"] = json::array({{{"nodes", json::array({0})}}});
  document["nodes"] = json::array({{{"mesh", 0}}});
  document["meshes"] = json::array({{{"primitives", json::array({primitive})}}});
  document["buffers"] = json::array({{{"byteLength", bufferBytes}}});
  document["bufferViews"] = views;
  document["accessors"] = accessors;
  return document;
}

// GLB: header, JSON chunk padded with spaces, BIN chunk padded with zeros.
std::vector<uint8_t> glbBytes(const std::string& json, std::vector<uint8_t> bin) {
  std::vector<uint8_t> text(json.begin(), json.end());
  while (text.size() % 4)
    text.push_back(' ');
  while (bin.size() % 4)
    bin.push_back(0);
  uint32_t total = uint32_t(12 + 8 + text.size() + 8 + bin.size());
  std::vector<uint8_t> bytes;
  appendRaw(bytes, std::vector<uint32_t>{0x46546C67, 2, total, uint32_t(text.size()), 0x4E4F534A}); // "glTF", "JSON"
  appendRaw(bytes, text);
  appendRaw(bytes, std::vector<uint32_t>{uint32_t(bin.size()), 0x004E4942}); // "BIN\0"
  appendRaw(bytes, bin);
  return bytes;
}

} // namespace

bool parseGltf(const uint8_t* data, size_t size, const std::string& name, const std::string& baseDir, Mesh& out,
               std::string& error) {
  if (size > std::numeric_limits<uint32_t>::max())
    return fail(error, name, "the file is " + std::to_string(size) + " bytes; glTF files over 4 GiB are not supported");
  bool binary = size >= 4 && std::memcmp(data, "glTF", 4) == 0;
  if (binary && !checkGlbContainer(data, size, name, error)) return false;
  tinygltf::Model model;
  if (!loadModel(data, size, binary, baseDir, name, model, error)) return false;
  Mesh mesh;
  if (!flattenScene(model, name, mesh, error)) return false;
  if (mesh.indices.empty()) return fail(error, name, "no triangles in the scene");
  out = std::move(mesh);
  return true;
}

bool loadGltf(const std::string& path, Mesh& out, std::string& error) {
  std::vector<uint8_t> bytes;
  if (!readFileBytes(path, bytes, error)) return false;
  std::string baseDir = std::filesystem::path(path).parent_path().string();
  return parseGltf(bytes.data(), bytes.size(), path, baseDir.empty() ? "." : baseDir, out, error);
}

MeshBounds meshBounds(const Mesh& mesh) {
  MeshBounds bounds = {glm::vec3(std::numeric_limits<float>::max()), glm::vec3(-std::numeric_limits<float>::max())};
  for (glm::vec3 p : mesh.positions)
    bounds.low = glm::min(bounds.low, p), bounds.high = glm::max(bounds.high, p);
  return bounds;
}

bool writeGltf(const std::string& path, const Mesh& mesh, bool binary, std::string& error) {
  if (!mesh.normals.empty() && mesh.normals.size() != mesh.positions.size())
    return fail(error, path, "writeGltf: normals and positions differ in count");
  std::vector<uint8_t> buffer;
  appendRaw(buffer, mesh.positions);
  appendRaw(buffer, mesh.normals);
  appendRaw(buffer, mesh.indices);
  nlohmann::json document = meshDocument(mesh, buffer.size());
  if (binary) return writeFileBytes(path, glbBytes(document.dump(), buffer), error);
  document["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64(buffer);
  std::string text = document.dump(1);
  return writeFileBytes(path, std::vector<uint8_t>(text.begin(), text.end()), error);
}

// ---- Surface sampling ----

namespace {

// PCG-style integer hash (one LCG step, then a permuted xorshift-multiply output).
uint32_t pcgHash(uint32_t input) {
  uint32_t state = input * 747796405u + 2891336453u;
  uint32_t word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
  return (word >> 22u) ^ word;
}

// The k-th uniform number in (0, 1) of the stream for `seed` (counter-based, so no short cycles).
double uniform(uint32_t seedHash, uint32_t k) {
  return (pcgHash(seedHash + k) + 0.5) / 4294967296.0;
}

// The triangles that take part (by first index) and their running total of area.
struct AreaTable {
  std::vector<size_t> triangles;
  std::vector<double> cumulativeArea;
};

AreaTable eligibleTriangles(const Mesh& mesh, glm::dvec3 direction, double minCos) {
  AreaTable table;
  double total = 0.0;
  size_t vertexCount = mesh.positions.size();
  for (size_t i = 0; i + 2 < mesh.indices.size(); i += 3) {
    const uint32_t* corner = &mesh.indices[i];
    if (corner[0] >= vertexCount || corner[1] >= vertexCount || corner[2] >= vertexCount) continue;
    glm::dvec3 a = mesh.positions[corner[0]], b = mesh.positions[corner[1]], c = mesh.positions[corner[2]];
    glm::dvec3 doubledArea = glm::cross(b - a, c - a);
    double area = 0.5 * glm::length(doubledArea);
    if (!(area > 0.0) || !std::isfinite(area)) continue; // degenerate: no surface, no normal
    if (glm::dot(doubledArea / (2.0 * area), direction) < minCos) continue;
    total += area;
    table.triangles.push_back(i);
    table.cumulativeArea.push_back(total);
  }
  return table;
}

} // namespace

std::vector<SurfacePoint> sampleSurface(const Mesh& mesh, uint32_t count, uint32_t seed, glm::dvec3 direction,
                                        double minCos) {
  double directionLength = glm::length(direction);
  if (directionLength > 0.0) direction /= directionLength;
  AreaTable table = eligibleTriangles(mesh, direction, minCos);
  std::vector<SurfacePoint> points;
  if (table.triangles.empty()) return points;
  uint32_t seedHash = pcgHash(seed);
  bool haveNormals = mesh.normals.size() == mesh.positions.size();
  points.reserve(count);
  for (uint32_t n = 0; n < count; ++n) {
    // Pick a triangle with probability proportional to its area, then a uniform point in it.
    double pick = uniform(seedHash, 3 * n) * table.cumulativeArea.back();
    size_t t = size_t(std::upper_bound(table.cumulativeArea.begin(), table.cumulativeArea.end(), pick) -
                      table.cumulativeArea.begin());
    const uint32_t* corner = &mesh.indices[table.triangles[std::min(t, table.triangles.size() - 1)]];
    double root = std::sqrt(uniform(seedHash, 3 * n + 1)), v = uniform(seedHash, 3 * n + 2);
    glm::dvec3 weights(1.0 - root, root * (1.0 - v), root * v);
    glm::dvec3 a = mesh.positions[corner[0]], b = mesh.positions[corner[1]], c = mesh.positions[corner[2]];
    glm::dvec3 normal = glm::normalize(glm::cross(b - a, c - a));
    if (haveNormals) {
      glm::dvec3 blended = weights.x * glm::dvec3(mesh.normals[corner[0]]) +
                           weights.y * glm::dvec3(mesh.normals[corner[1]]) +
                           weights.z * glm::dvec3(mesh.normals[corner[2]]);
      normal = unitOr(blended, normal); // opposite corner normals can cancel: fall back to the face
    }
    points.push_back({weights.x * a + weights.y * b + weights.z * c, normal});
  }
  return points;
}

} // namespace hair
