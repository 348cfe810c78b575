// CPU tests of the asset loaders: .tfx and .hair strand files and glTF meshes. Each test writes its
// own small file (into the build tree), loads it back bit-exactly, or breaks one thing in it and
// checks the error names the file and the reason. The real Sintel asset in ../shared is loaded when
// present, and the surface sampler that places roots on a mesh is checked for placement and
// determinism.
#include "hair/mesh.h"
#include "hair/strand_files.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>

namespace {

namespace fs = std::filesystem;
using hair::Mesh;
using hair::StrandFile;
using nlohmann::json;

std::string outputPath(const std::string& file) {
  fs::path dir = fs::path(STRANDS_TEST_OUTPUT_DIR) / "loader";
  fs::create_directories(dir);
  return (dir / file).string();
}

std::vector<uint8_t> readBytes(const std::string& path) {
  std::vector<uint8_t> bytes;
  std::string error;
  EXPECT_TRUE(hair::readFileBytes(path, bytes, error)) << error;
  return bytes;
}

template <typename T> void put(std::vector<uint8_t>& bytes, size_t offset, T value) {
  ASSERT_LE(offset + sizeof(T), bytes.size());
  std::memcpy(bytes.data() + offset, &value, sizeof(T));
}

// Distinct float-representable positions, so a round trip through float is exact.
StrandFile sampleStrands(const std::vector<size_t>& vertexCounts) {
  StrandFile file;
  for (size_t s = 0; s < vertexCounts.size(); ++s) {
    std::vector<glm::dvec3> strand;
    for (size_t v = 0; v < vertexCounts[s]; ++v)
      strand.push_back(glm::dvec3(float(s) + 0.1f * float(v), -1.7f * float(v), float(0.3 / (s + 1))));
    file.strands.push_back(strand);
  }
  return file;
}

// A valid file written by the writer, as bytes, for a test to break.
std::vector<uint8_t> tfxBytes(size_t strands, size_t vertices) {
  std::string path = outputPath("base.tfx"), error;
  EXPECT_TRUE(hair::writeTfx(path, sampleStrands(std::vector<size_t>(strands, vertices)), error)) << error;
  return readBytes(path);
}

std::vector<uint8_t> hairBytes(const std::vector<size_t>& vertexCounts) {
  std::string path = outputPath("base.hair"), error;
  EXPECT_TRUE(hair::writeHair(path, sampleStrands(vertexCounts), error)) << error;
  return readBytes(path);
}

std::string tfxError(const std::vector<uint8_t>& bytes, const std::string& name) {
  StrandFile file;
  std::string error;
  EXPECT_FALSE(hair::parseTfx(bytes.data(), bytes.size(), name, file, error));
  return error;
}

std::string hairError(const std::vector<uint8_t>& bytes, const std::string& name) {
  StrandFile file;
  std::string error;
  EXPECT_FALSE(hair::parseHair(bytes.data(), bytes.size(), name, file, error));
  return error;
}

void expectSameStrands(const StrandFile& loaded, const StrandFile& written) {
  ASSERT_EQ(loaded.strands.size(), written.strands.size());
  for (size_t s = 0; s < written.strands.size(); ++s) {
    ASSERT_EQ(loaded.strands[s].size(), written.strands[s].size()) << "strand " << s;
    for (size_t v = 0; v < written.strands[s].size(); ++v)
      EXPECT_EQ(loaded.strands[s][v], written.strands[s][v]) << "strand " << s << " vertex " << v; // bit-exact
  }
}

// ---- TressFX .tfx ----

TEST(TfxLoader, RoundTripIsBitExact) {
  StrandFile written = sampleStrands({4, 4, 4});
  written.inverseMasses = {{0, 1, 1, 1}, {0, 0, 0.5f, 1}, {0, 1, 1, 0.25f}}; // a second pinned vertex too
  std::string path = outputPath("round_trip.tfx"), error;
  ASSERT_TRUE(hair::writeTfx(path, written, error)) << error;
  EXPECT_EQ(fs::file_size(path), 160u + 3 * 4 * 16);
  StrandFile loaded;
  ASSERT_TRUE(hair::loadStrandFile(path, loaded, error)) << error;
  expectSameStrands(loaded, written);
  EXPECT_EQ(loaded.inverseMasses, written.inverseMasses);
}

TEST(TfxLoader, WriterPinsTheRootWhenNoMassesAreGiven) {
  std::string path = outputPath("default_masses.TFX"), error; // the extension is matched in any case
  ASSERT_TRUE(hair::writeTfx(path, sampleStrands({3, 3}), error)) << error;
  StrandFile loaded;
  ASSERT_TRUE(hair::loadStrandFile(path, loaded, error)) << error;
  EXPECT_EQ(loaded.inverseMasses, (std::vector<std::vector<float>>{{0, 1, 1}, {0, 1, 1}}));
}

TEST(TfxLoader, WriterRejectsStrandsOfDifferentLengths) {
  std::string error;
  EXPECT_FALSE(hair::writeTfx(outputPath("ragged.tfx"), sampleStrands({3, 4}), error));
  EXPECT_NE(error.find("ragged.tfx: writeTfx: strand 1 has 4 vertices, strand 0 has 3"), std::string::npos) << error;
}

TEST(TfxLoader, TruncatedHeader) {
  std::vector<uint8_t> bytes = tfxBytes(2, 4);
  bytes.resize(100);
  EXPECT_EQ(tfxError(bytes, "short.tfx"),
            "short.tfx: header: the file is 100 bytes, shorter than the 160-byte TressFX header");
}

TEST(TfxLoader, CountsThatDoNotMatchTheFileSize) {
  std::vector<uint8_t> bytes = tfxBytes(2, 4); // 160 + 2 x 4 x 16 = 288 bytes
  put<uint32_t>(bytes, 4, 3);                  // numHairStrands: one more than the file holds
  EXPECT_EQ(tfxError(bytes, "counts.tfx"), "counts.tfx: header: numHairStrands x numVerticesPerStrand x 16 bytes at "
                                           "offsetVertexPosition 160 runs past the end of the file (288 bytes)");
}

TEST(TfxLoader, OffsetPastTheEnd) {
  std::vector<uint8_t> bytes = tfxBytes(2, 4);
  put<uint32_t>(bytes, 12, 4000); // offsetVertexPosition
  EXPECT_NE(tfxError(bytes, "offset.tfx")
                .find("offset.tfx: header: numHairStrands x numVerticesPerStrand x 16 bytes at "
                      "offsetVertexPosition 4000 runs past the end of the file (288 bytes)"),
            std::string::npos);
  bytes = tfxBytes(2, 4);
  put<uint32_t>(bytes, 28, 200); // offsetVertexColor: 8 x 16 bytes from 200 end at 328 > 288
  EXPECT_EQ(tfxError(bytes, "color.tfx"), "color.tfx: header: numHairStrands x numVerticesPerStrand x 16 bytes at "
                                          "offsetVertexColor 200 runs past the end of the file (288 bytes)");
  bytes = tfxBytes(2, 4);
  put<uint32_t>(bytes, 12, 16); // inside the header
  EXPECT_EQ(tfxError(bytes, "inside.tfx"),
            "inside.tfx: header: offsetVertexPosition 16 points into the 160-byte header");
}

TEST(TfxLoader, HugeCountsAreRejectedBeforeAllocating) {
  std::vector<uint8_t> bytes = tfxBytes(2, 4);
  put<uint32_t>(bytes, 4, 0xFFFFFFFFu);
  put<uint32_t>(bytes, 8, 0xFFFFFFFFu); // the product needs 64 bits
  EXPECT_EQ(tfxError(bytes, "huge.tfx"), "huge.tfx: header: numHairStrands x numVerticesPerStrand = "
                                         "18446744065119617025 vertices is more than the limit of 67108864");
}

TEST(TfxLoader, NanAndInfinitePositions) {
  std::vector<uint8_t> bytes = tfxBytes(2, 4);
  put(bytes, 160 + (1 * 4 + 2) * 16 + 4, std::numeric_limits<float>::quiet_NaN()); // strand 1, vertex 2, y
  std::string error = tfxError(bytes, "nan.tfx");
  EXPECT_EQ(error.rfind("nan.tfx: strand 1, vertex 2: position (", 0), 0u) << error;
  EXPECT_NE(error.find("is not finite"), std::string::npos) << error;
  bytes = tfxBytes(2, 4);
  put(bytes, 160 + 3 * 16, std::numeric_limits<float>::infinity()); // strand 0, vertex 3, x
  EXPECT_NE(tfxError(bytes, "inf.tfx").find("inf.tfx: strand 0, vertex 3: position (inf"), std::string::npos);
}

TEST(TfxLoader, NegativeAndNonFiniteInverseMasses) {
  std::vector<uint8_t> bytes = tfxBytes(2, 4);
  put(bytes, 160 + (1 * 4 + 3) * 16 + 12, -1.0f); // strand 1, vertex 3, w
  EXPECT_EQ(tfxError(bytes, "negative.tfx"), "negative.tfx: strand 1, vertex 3: inverse mass (w) is negative");
  bytes = tfxBytes(2, 4);
  put(bytes, 160 + 2 * 16 + 12, std::numeric_limits<float>::quiet_NaN()); // strand 0, vertex 2, w
  EXPECT_EQ(tfxError(bytes, "nan_w.tfx"), "nan_w.tfx: strand 0, vertex 2: inverse mass (w) is not finite");
}

TEST(TfxLoader, ZeroStrandsAndTooFewVertices) {
  std::vector<uint8_t> bytes = tfxBytes(2, 4);
  put<uint32_t>(bytes, 4, 0);
  EXPECT_EQ(tfxError(bytes, "empty.tfx"), "empty.tfx: header: numHairStrands is 0: no strands");
  put<uint32_t>(bytes, 4, 2);
  put<uint32_t>(bytes, 8, 1);
  EXPECT_EQ(tfxError(bytes, "one.tfx"),
            "one.tfx: header: numVerticesPerStrand is 1, so strand 0 has 1 vertex; a strand needs at least 2");
  put<uint32_t>(bytes, 8, 0);
  EXPECT_EQ(tfxError(bytes, "zero.tfx"), "zero.tfx: header: numVerticesPerStrand is 0");
}

TEST(TfxLoader, VersionMustBeFinite) {
  std::vector<uint8_t> bytes = tfxBytes(2, 4);
  put(bytes, 0, std::numeric_limits<float>::quiet_NaN());
  EXPECT_NE(tfxError(bytes, "version.tfx").find("version.tfx: header: version is not a finite number"),
            std::string::npos);
}

// ---- Cem Yuksel .hair ----

TEST(HairLoader, RoundTripOfEqualStrandsUsesTheDefaultSegments) {
  StrandFile written = sampleStrands({5, 5, 5});
  std::string path = outputPath("uniform.hair"), error;
  ASSERT_TRUE(hair::writeHair(path, written, error)) << error;
  std::vector<uint8_t> bytes = readBytes(path);
  ASSERT_EQ(bytes.size(), 128u + 15 * 12); // no segments array
  uint32_t flags, defaultSegments;
  std::memcpy(&flags, &bytes[12], 4);
  std::memcpy(&defaultSegments, &bytes[16], 4);
  EXPECT_EQ(flags, 2u);
  EXPECT_EQ(defaultSegments, 4u);
  StrandFile loaded;
  ASSERT_TRUE(hair::loadStrandFile(path, loaded, error)) << error;
  expectSameStrands(loaded, written);
  EXPECT_TRUE(loaded.inverseMasses.empty());
}

TEST(HairLoader, RoundTripOfVaryingStrandsUsesTheSegmentsArray) {
  StrandFile written = sampleStrands({2, 7, 3, 4});
  std::string path = outputPath("varying.hair"), error;
  ASSERT_TRUE(hair::writeHair(path, written, error)) << error;
  EXPECT_EQ(fs::file_size(path), 128u + 4 * 2 + 16 * 12);
  StrandFile loaded;
  ASSERT_TRUE(hair::loadStrandFile(path, loaded, error)) << error;
  expectSameStrands(loaded, written);
}

TEST(HairLoader, TruncatedHeader) {
  std::vector<uint8_t> bytes = hairBytes({3, 3});
  bytes.resize(127);
  EXPECT_EQ(hairError(bytes, "short.hair"),
            "short.hair: header: the file is 127 bytes, shorter than the 128-byte .hair header");
}

TEST(HairLoader, BadMagic) {
  std::vector<uint8_t> bytes = hairBytes({3, 3});
  bytes[3] = 0x01;
  EXPECT_EQ(hairError(bytes, "magic.hair"), "magic.hair: header: magic is \"HAI\\x01\", not \"HAIR\"");
}

TEST(HairLoader, CountsThatDoNotMatchTheFileSize) {
  std::vector<uint8_t> bytes = hairBytes({3, 3}); // 128 + 6 x 12 = 200 bytes
  bytes.resize(190);
  EXPECT_EQ(hairError(bytes, "cut.hair"), "cut.hair: header: number of points x 12 bytes of the points array at "
                                          "offset 128 runs past the end of the file (190 bytes)");
  bytes = hairBytes({2, 3});       // segments array: 128 + 4, points from 132
  put<uint32_t>(bytes, 4, 100000); // number of strands: its segments array alone outgrows the file
  EXPECT_EQ(hairError(bytes, "strands.hair"), "strands.hair: header: number of strands x 2 bytes of the segments "
                                              "array at offset 128 runs past the end of the file (192 bytes)");
}

TEST(HairLoader, SegmentsMustAddUpToThePointCount) {
  std::vector<uint8_t> bytes = hairBytes({2, 3, 4});
  put<uint16_t>(bytes, 128 + 2, 1); // strand 1: 1 segment instead of 2
  EXPECT_EQ(hairError(bytes, "sum.hair"),
            "sum.hair: segments array: the strands' segments + 1 add up to 8 points, but the header's number of "
            "points is 9");
}

TEST(HairLoader, DefaultSegmentsMustMatchThePointCount) {
  std::vector<uint8_t> bytes = hairBytes({4, 4});
  put<uint32_t>(bytes, 16, 2); // default segments 2: 2 x 3 points, but the header says 8
  EXPECT_EQ(hairError(bytes, "default.hair"), "default.hair: header: no segments array, so 2 strands x (default "
                                              "segments 2 + 1) = 6 points, but the number of points is 8");
  put<uint32_t>(bytes, 16, 0);
  EXPECT_NE(hairError(bytes, "zero.hair")
                .find("zero.hair: header: no segments array and the default segments per "
                      "strand is 0, so strand 0 has 1 vertex"),
            std::string::npos);
}

TEST(HairLoader, HugeCountsAreRejectedBeforeAllocating) {
  std::vector<uint8_t> bytes = hairBytes({3, 3});
  put<uint32_t>(bytes, 4, 0xFFFFFFFFu);
  put<uint32_t>(bytes, 8, 0xFFFFFFFFu);
  EXPECT_EQ(hairError(bytes, "huge.hair"),
            "huge.hair: header: number of points = 4294967295 vertices is more than the limit of 67108864");
}

TEST(HairLoader, NanPosition) {
  std::vector<uint8_t> bytes = hairBytes({3, 3});
  put(bytes, 128 + 4 * 12 + 8, std::numeric_limits<float>::quiet_NaN()); // point 4 = strand 1, vertex 1, z
  std::string error = hairError(bytes, "nan.hair");
  EXPECT_EQ(error.rfind("nan.hair: strand 1, vertex 1: position (", 0), 0u) << error;
  EXPECT_NE(error.find("nan) is not finite"), std::string::npos) << error;
}

TEST(HairLoader, ZeroStrandsOneVertexStrandsAndNoPoints) {
  std::vector<uint8_t> bytes = hairBytes({3, 3});
  put<uint32_t>(bytes, 4, 0);
  EXPECT_EQ(hairError(bytes, "empty.hair"), "empty.hair: header: number of strands is 0: no strands");
  bytes = hairBytes({3, 1, 2}); // the writer stores a 1-vertex strand; the reader refuses it
  EXPECT_EQ(hairError(bytes, "one.hair"),
            "one.hair: segments array: strand 1 has 0 segments (1 vertex); a strand needs at least 2");
  bytes = hairBytes({3, 3});
  put<uint32_t>(bytes, 12, 0); // flags: no points array
  EXPECT_EQ(hairError(bytes, "flags.hair"),
            "flags.hair: header: flags 0 have no points array (bit 2), so the file stores no positions");
}

// ---- Loading by path ----

TEST(StrandFileLoader, MissingUnreadableAndUnknownFiles) {
  StrandFile file;
  std::string error;
  std::string missing = outputPath("missing.tfx");
  fs::remove(missing);
  EXPECT_FALSE(hair::loadStrandFile(missing, file, error));
  EXPECT_EQ(error, missing + ": cannot open: No such file or directory");
  std::string directory = outputPath("directory.hair");
  fs::create_directories(directory);
  EXPECT_FALSE(hair::loadStrandFile(directory, file, error));
  EXPECT_EQ(error, directory + ": cannot read: is a directory");
  EXPECT_FALSE(hair::loadStrandFile("strands.obj", file, error));
  EXPECT_EQ(error, "strands.obj: unknown strand file extension \".obj\" (expected .tfx or .hair)");
  EXPECT_FALSE(hair::loadStrandFile("noextension", file, error));
  EXPECT_EQ(error, "noextension: unknown strand file extension \"\" (expected .tfx or .hair)");
}

// ---- glTF ----

// A unit square in z = 0, counter-clockwise seen from +z, as two triangles.
Mesh squareMesh() {
  Mesh mesh;
  mesh.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  mesh.indices = {0, 1, 2, 0, 2, 3};
  return mesh;
}

// The .gltf JSON the writer makes for `mesh`, for a test to edit.
nlohmann::json gltfDocument(const Mesh& mesh, const std::string& file) {
  std::string path = outputPath(file), error;
  EXPECT_TRUE(hair::writeGltf(path, mesh, false, error)) << error;
  std::vector<uint8_t> bytes = readBytes(path);
  return nlohmann::json::parse(bytes.begin(), bytes.end());
}

bool parseDocument(const nlohmann::json& document, const std::string& name, Mesh& mesh, std::string& error) {
  std::string text = document.dump();
  return hair::parseGltf(reinterpret_cast<const uint8_t*>(text.data()), text.size(), name, "", mesh, error);
}

std::string documentError(const nlohmann::json& document, const std::string& name) {
  Mesh mesh;
  std::string error;
  EXPECT_FALSE(parseDocument(document, name, mesh, error));
  return error;
}

std::string gltfBytesError(const std::vector<uint8_t>& bytes, const std::string& name) {
  Mesh mesh;
  std::string error;
  EXPECT_FALSE(hair::parseGltf(bytes.data(), bytes.size(), name, "", mesh, error));
  return error;
}

void expectSameMesh(const Mesh& loaded, const Mesh& written) {
  EXPECT_EQ(loaded.positions, written.positions); // bit-exact
  EXPECT_EQ(loaded.normals, written.normals);
  EXPECT_EQ(loaded.indices, written.indices);
}

TEST(GltfLoader, RoundTripOfGlbAndGltfIsBitExact) {
  Mesh written;
  written.positions = {{0.1f, -2.5f, 3.25f}, {1e-3f, 7.0f, -0.3f}, {-4.0f, 0.5f, 1e4f}, {2.0f, 2.0f, 2.0f}};
  written.normals = {{0, 0, 1}, {0, 1, 0}, {1, 0, 0}, {0, 0, -1}}; // exactly unit, so normalising keeps them
  written.indices = {0, 1, 2, 2, 1, 3};
  for (bool binary : {true, false}) {
    std::string path = outputPath(binary ? "round_trip.glb" : "round_trip.gltf"), error;
    ASSERT_TRUE(hair::writeGltf(path, written, binary, error)) << error;
    Mesh loaded;
    ASSERT_TRUE(hair::loadGltf(path, loaded, error)) << error;
    expectSameMesh(loaded, written);
  }
}

TEST(GltfLoader, ComputesAreaWeightedNormalsWhenTheFileHasNone) {
  Mesh mesh;
  std::string error;
  ASSERT_TRUE(hair::writeGltf(outputPath("no_normals.glb"), squareMesh(), true, error)) << error;
  ASSERT_TRUE(hair::loadGltf(outputPath("no_normals.glb"), mesh, error)) << error;
  ASSERT_EQ(mesh.normals.size(), 4u);
  for (glm::vec3 normal : mesh.normals)
    EXPECT_EQ(normal, glm::vec3(0, 0, 1));
  // A fold: two triangles at right angles, the larger one dominates the shared vertices' normals.
  Mesh fold;
  fold.positions = {{0, 0, 0}, {0, 1, 0}, {3, 0, 0}, {0, 0, 1}};
  fold.indices = {0, 2, 1, 0, 1, 3}; // normals +z (area 1.5) and +x (area 0.5)
  ASSERT_TRUE(parseDocument(gltfDocument(fold, "fold.gltf"), "fold.gltf", mesh, error)) << error;
  glm::vec3 expected = glm::normalize(glm::vec3(0.5f, 0, 1.5f));
  EXPECT_NEAR(glm::distance(mesh.normals[0], expected), 0.0f, 1e-6f);
  EXPECT_EQ(mesh.normals[2], glm::vec3(0, 0, 1));
  EXPECT_EQ(mesh.normals[3], glm::vec3(1, 0, 0));
}

TEST(GltfLoader, AppliesNodeTransformsOverTheSceneTree) {
  nlohmann::json document = gltfDocument(squareMesh(), "nodes.gltf");
  // Node 1 (root) translates by (10, 0, 0) and holds node 0, which scales by 2 and draws the mesh.
  document["nodes"][0]["scale"] = json::array({2, 2, 2});
  document["nodes"].push_back({{"translation", json::array({10, 0, 0})}, {"children", json::array({0})}});
  document["scenes"][0]["nodes"] = json::array({1});
  Mesh mesh;
  std::string error;
  ASSERT_TRUE(parseDocument(document, "nodes.gltf", mesh, error)) << error;
  EXPECT_EQ(mesh.positions[2], glm::vec3(12, 2, 0));
  // With no scene, every root node is drawn; a column-major matrix on the root moves it.
  document.erase("scene");
  document.erase("scenes");
  document["nodes"][1].erase("translation");
  document["nodes"][1]["matrix"] = json::array({1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 5, 1});
  ASSERT_TRUE(parseDocument(document, "nodes.gltf", mesh, error)) << error;
  ASSERT_EQ(mesh.positions.size(), 4u);
  EXPECT_EQ(mesh.positions[2], glm::vec3(2, 2, 5));
}

TEST(GltfLoader, MirroringNodeKeepsComputedNormalsConsistent) {
  nlohmann::json document = gltfDocument(squareMesh(), "mirror.gltf");
  document["nodes"][0]["scale"] = json::array({-1, 1, 1}); // reverses the winding; normals must not flip
  Mesh mesh;
  std::string error;
  ASSERT_TRUE(parseDocument(document, "mirror.gltf", mesh, error)) << error;
  for (glm::vec3 normal : mesh.normals)
    EXPECT_EQ(normal, glm::vec3(0, 0, 1));
}

std::string base64(const std::vector<uint8_t>& bytes) {
  const char* digits = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string text;
  for (size_t i = 0; i < bytes.size(); i += 3) {
    size_t left = bytes.size() - i; // 1, 2 or 3 or more bytes in this group
    uint32_t group = uint32_t(bytes[i]) << 16;
    if (left > 1) group |= uint32_t(bytes[i + 1]) << 8;
    if (left > 2) group |= bytes[i + 2];
    text += digits[group >> 18];
    text += digits[(group >> 12) & 63];
    text += left > 1 ? digits[(group >> 6) & 63] : '=';
    text += left > 2 ? digits[group & 63] : '=';
  }
  return text;
}

TEST(GltfLoader, ReadsByteAndShortIndicesAndStridedPositions) {
  // One buffer: 3 positions at a 16-byte stride, 3 byte indices, then 3 short indices.
  std::vector<uint8_t> buffer(60, 0);
  float corners[3][3] = {{0, 0, 0}, {2, 0, 0}, {0, 2, 0}};
  for (int v = 0; v < 3; ++v)
    std::memcpy(&buffer[16 * v], corners[v], 12);
  buffer[48] = 0, buffer[49] = 1, buffer[50] = 2;
  uint16_t shorts[3] = {2, 1, 0};
  std::memcpy(&buffer[52], shorts, 6);
  nlohmann::json document = gltfDocument(squareMesh(), "indices.gltf");
  document["buffers"] =
      json::array({{{"byteLength", 60}, {"uri", "data:application/octet-stream;base64," + base64(buffer)}}});
  document["bufferViews"] = json::array({{{"buffer", 0}, {"byteLength", 48}, {"byteStride", 16}},
                                         {{"buffer", 0}, {"byteOffset", 48}, {"byteLength", 12}}});
  document["accessors"] =
      json::array({{{"bufferView", 0}, {"componentType", 5126}, {"count", 3}, {"type", "VEC3"}},
                   {{"bufferView", 1}, {"componentType", 5121}, {"count", 3}, {"type", "SCALAR"}},
                   {{"bufferView", 1}, {"byteOffset", 4}, {"componentType", 5123}, {"count", 3}, {"type", "SCALAR"}}});
  document["meshes"][0]["primitives"] = json::array(
      {{{"attributes", {{"POSITION", 0}}}, {"indices", 1}}, {{"attributes", {{"POSITION", 0}}}, {"indices", 2}}});
  Mesh mesh;
  std::string error;
  ASSERT_TRUE(parseDocument(document, "indices.gltf", mesh, error)) << error;
  ASSERT_EQ(mesh.positions.size(), 6u);
  EXPECT_EQ(mesh.positions[4], glm::vec3(2, 0, 0));
  EXPECT_EQ(mesh.indices, (std::vector<uint32_t>{0, 1, 2, 5, 4, 3}));
  EXPECT_EQ(mesh.normals[0], glm::vec3(0, 0, 1));
  EXPECT_EQ(mesh.normals[3], glm::vec3(0, 0, -1)); // the second primitive winds the other way
}

TEST(GltfLoader, ReadsAnExternalBufferFromTheFilesDirectory) {
  Mesh square = squareMesh();
  nlohmann::json document = gltfDocument(square, "external.gltf");
  std::vector<uint8_t> payload(48 + 24); // the writer's layout: positions, then indices
  std::memcpy(payload.data(), square.positions.data(), 48);
  std::memcpy(payload.data() + 48, square.indices.data(), 24);
  std::string error;
  ASSERT_TRUE(hair::writeFileBytes(outputPath("external.bin"), payload, error)) << error;
  document["buffers"][0]["uri"] = "external.bin";
  std::string text = document.dump();
  ASSERT_TRUE(hair::writeFileBytes(outputPath("external.gltf"), {text.begin(), text.end()}, error)) << error;
  Mesh mesh;
  ASSERT_TRUE(hair::loadGltf(outputPath("external.gltf"), mesh, error)) << error;
  square.normals.assign(4, {0, 0, 1});
  expectSameMesh(mesh, square);
  // From memory with no base directory, nothing outside the data is read.
  std::string message = documentError(document, "memory.gltf");
  EXPECT_NE(message.find("memory.gltf: glTF: File not found : external.bin"), std::string::npos) << message;
  EXPECT_NE(message.find("external files are read only when the file is loaded from a directory"), std::string::npos);
}

TEST(GltfLoader, NonTrianglePrimitive) {
  nlohmann::json document = gltfDocument(squareMesh(), "lines.gltf");
  document["meshes"][0]["name"] = "head";
  document["meshes"][0]["primitives"][0]["mode"] = 1;
  EXPECT_EQ(documentError(document, "lines.gltf"),
            "lines.gltf: mesh 0 (\"head\") primitive 0: mode 1 is not TRIANGLES (4); only triangle lists are "
            "supported");
}

TEST(GltfLoader, IndexOutOfRange) {
  Mesh mesh = squareMesh();
  mesh.indices[4] = 4; // the writer stores it; the reader must refuse it
  EXPECT_EQ(documentError(gltfDocument(mesh, "index.gltf"), "index.gltf"),
            "index.gltf: mesh 0 (\"\") primitive 0 indices: index 4 at position 4 is out of range (the primitive "
            "has 4 vertices)");
}

TEST(GltfLoader, AccessorAndBufferViewRanges) {
  nlohmann::json document = gltfDocument(squareMesh(), "ranges.gltf");
  document["accessors"][0]["count"] = 5; // POSITION: 5 x 12 bytes in a 48-byte view
  EXPECT_EQ(documentError(document, "ranges.gltf"),
            "ranges.gltf: mesh 0 (\"\") primitive 0 POSITION: 5 elements of 12 bytes (stride 12) from byte 0 run past "
            "the end of buffer view 0 (48 bytes)");
  document = gltfDocument(squareMesh(), "ranges.gltf");
  document["bufferViews"][0]["byteOffset"] = 40; // 48 bytes from 40 in a 72-byte buffer
  EXPECT_EQ(documentError(document, "view.gltf"),
            "view.gltf: mesh 0 (\"\") primitive 0 POSITION: buffer view 0 (48 bytes from byte 40) runs past the end "
            "of buffer 0 (72 bytes)");
  document = gltfDocument(squareMesh(), "ranges.gltf");
  document["accessors"][0]["componentType"] = 5123; // unsigned short positions
  EXPECT_NE(
      documentError(document, "type.gltf").find("type.gltf: mesh 0 (\"\") primitive 0 POSITION: must be float VEC3"),
      std::string::npos);
  document = gltfDocument(squareMesh(), "ranges.gltf");
  document["accessors"][1]["componentType"] = 5126; // float indices
  EXPECT_NE(documentError(document, "float.gltf").find("indices: must be unsigned byte, short or int scalars"),
            std::string::npos);
}

TEST(GltfLoader, NanPositionAndNoTriangles) {
  Mesh mesh = squareMesh();
  mesh.positions[1].y = std::numeric_limits<float>::quiet_NaN();
  EXPECT_EQ(documentError(gltfDocument(mesh, "nan.gltf"), "nan.gltf"),
            "nan.gltf: mesh 0 (\"\") primitive 0 POSITION: element 1 is not finite");
  nlohmann::json document = gltfDocument(squareMesh(), "empty.gltf");
  document["scenes"][0]["nodes"] = json::array();
  EXPECT_EQ(documentError(document, "empty.gltf"), "empty.gltf: no triangles in the scene");
}

TEST(GltfLoader, NodeCycleIsAnError) {
  nlohmann::json document = gltfDocument(squareMesh(), "cycle.gltf");
  document["nodes"][0]["children"] = json::array({0});
  EXPECT_EQ(documentError(document, "cycle.gltf"),
            "cycle.gltf: node 0 is reached twice (the node hierarchy must be a tree)");
}

TEST(GltfLoader, TinygltfErrorsAreIncluded) {
  std::string text = "{ \"asset\": { \"version\": \"2.0\" }, \"meshes\": [ oops ] }";
  std::string error = gltfBytesError({text.begin(), text.end()}, "bad.gltf");
  EXPECT_EQ(error.rfind("bad.gltf: glTF: ", 0), 0u) << error;
  EXPECT_NE(error.find("parse error"), std::string::npos) << error; // nlohmann's words, through tinygltf
}

TEST(GltfLoader, CorruptGlb) {
  std::string path = outputPath("corrupt.glb"), error;
  ASSERT_TRUE(hair::writeGltf(path, squareMesh(), true, error)) << error;
  std::vector<uint8_t> good = readBytes(path), bytes = good;
  bytes.resize(good.size() / 2);
  EXPECT_EQ(gltfBytesError(bytes, "cut.glb"), "cut.glb: glb: the header's length " + std::to_string(good.size()) +
                                                  " is more than the file's " + std::to_string(bytes.size()) +
                                                  " bytes (truncated?)");
  uint32_t jsonLength;
  std::memcpy(&jsonLength, &good[12], 4);
  bytes = good;
  put<uint32_t>(bytes, 20 + jsonLength, uint32_t(good.size() - 20 - jsonLength)); // BIN length 8 bytes too long
  EXPECT_EQ(gltfBytesError(bytes, "bin.glb"),
            "bin.glb: glb: chunk 1 at byte offset " + std::to_string(20 + jsonLength) + ": length " +
                std::to_string(good.size() - 20 - jsonLength) + " runs past the end of the file (" +
                std::to_string(good.size()) + " bytes)");
  bytes = good;
  bytes[20] = '#'; // the JSON's opening brace
  EXPECT_EQ(gltfBytesError(bytes, "json.glb").rfind("json.glb: glTF: ", 0), 0u);
  EXPECT_EQ(gltfBytesError({good.begin(), good.begin() + 10}, "tiny.glb"),
            "tiny.glb: glb: the file is 10 bytes, too short for a GLB header and chunk");
  Mesh mesh;
  EXPECT_FALSE(hair::loadGltf(outputPath("missing.glb"), mesh, error));
  EXPECT_NE(error.find("missing.glb: cannot open: No such file or directory"), std::string::npos) << error;
}

// ---- Surface sampling ----

// A 2 x 2 x 2 cube centred on the origin with outward normals, two triangles a face.
Mesh cubeMesh() {
  Mesh mesh;
  for (int axis = 0; axis < 3; ++axis)
    for (int side = -1; side <= 1; side += 2) {
      glm::vec3 n(0), u(0), v(0);
      n[axis] = float(side), u[(axis + 1) % 3] = 1, v[(axis + 2) % 3] = float(side);
      uint32_t base = uint32_t(mesh.positions.size());
      for (glm::vec2 corner : {glm::vec2(-1, -1), glm::vec2(1, -1), glm::vec2(1, 1), glm::vec2(-1, 1)}) {
        mesh.positions.push_back(n + corner.x * u + corner.y * v);
        mesh.normals.push_back(n);
      }
      for (uint32_t i : {0u, 1u, 2u, 0u, 2u, 3u})
        mesh.indices.push_back(base + i);
    }
  return mesh;
}

// Distance from p to triangle abc: to the plane when p projects inside, else to the nearest edge.
double distanceToSegment(glm::dvec3 p, glm::dvec3 a, glm::dvec3 b) {
  double t = glm::clamp(glm::dot(p - a, b - a) / glm::dot(b - a, b - a), 0.0, 1.0);
  return glm::distance(p, a + t * (b - a));
}

double distanceToTriangle(glm::dvec3 p, glm::dvec3 a, glm::dvec3 b, glm::dvec3 c) {
  glm::dvec3 n = glm::cross(b - a, c - a);
  double edges = std::min({distanceToSegment(p, a, b), distanceToSegment(p, b, c), distanceToSegment(p, c, a)});
  if (glm::dot(n, n) == 0.0) return edges;
  bool inside = glm::dot(glm::cross(b - a, p - a), n) >= 0 && glm::dot(glm::cross(c - b, p - b), n) >= 0 &&
                glm::dot(glm::cross(a - c, p - c), n) >= 0;
  return inside ? std::abs(glm::dot(p - a, glm::normalize(n))) : edges;
}

double distanceToMesh(const Mesh& mesh, glm::dvec3 p) {
  double best = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < mesh.indices.size(); i += 3)
    best = std::min(best, distanceToTriangle(p, mesh.positions[mesh.indices[i]], mesh.positions[mesh.indices[i + 1]],
                                             mesh.positions[mesh.indices[i + 2]]));
  return best;
}

TEST(MeshSurface, PointsLieOnTheTrianglesWithUnitNormals) {
  Mesh mesh = cubeMesh();
  std::vector<hair::SurfacePoint> points = hair::sampleSurface(mesh, 500, 7, {0, 0, 0}, -2.0);
  ASSERT_EQ(points.size(), 500u);
  for (const hair::SurfacePoint& point : points) {
    EXPECT_LT(distanceToMesh(mesh, point.position), 1e-12);
    EXPECT_NEAR(glm::length(point.normal), 1.0, 1e-12);
    int axis = 0; // the face the point is on: where |coordinate| is largest (1)
    for (int k = 1; k < 3; ++k)
      if (std::abs(point.position[k]) > std::abs(point.position[axis])) axis = k;
    glm::dvec3 outward(0.0);
    outward[axis] = point.position[axis] > 0 ? 1.0 : -1.0;
    EXPECT_NEAR(glm::dot(point.normal, outward), 1.0, 1e-12);
  }
  EXPECT_TRUE(hair::sampleSurface(mesh, 0, 7, {0, 0, 0}, -2.0).empty());
}

TEST(MeshSurface, DeterministicFromTheSeed) {
  Mesh mesh = cubeMesh();
  std::vector<hair::SurfacePoint> a = hair::sampleSurface(mesh, 64, 3, {0, 0, 0}, -2.0);
  std::vector<hair::SurfacePoint> b = hair::sampleSurface(mesh, 64, 3, {0, 0, 0}, -2.0);
  std::vector<hair::SurfacePoint> c = hair::sampleSurface(mesh, 64, 4, {0, 0, 0}, -2.0);
  size_t same = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].position, b[i].position);
    EXPECT_EQ(a[i].normal, b[i].normal);
    same += a[i].position == c[i].position;
  }
  EXPECT_EQ(same, 0u) << "another seed gives other points";
}

TEST(MeshSurface, SpreadsByAreaAndFiltersByDirection) {
  Mesh mesh;
  mesh.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 5}, {3, 0, 5}, {0, 1, 5}}; // areas 0.5 and 1.5
  mesh.indices = {0, 1, 2, 3, 4, 5};
  mesh.normals.assign(6, {0, 0, 1});
  std::vector<hair::SurfacePoint> points = hair::sampleSurface(mesh, 20000, 11, {0, 0, 0}, -2.0);
  double onSmall = 0;
  for (const hair::SurfacePoint& point : points)
    onSmall += point.position.z == 0.0;
  EXPECT_NEAR(onSmall / points.size(), 0.25, 0.015); // 4 sigma is 0.012
  Mesh cube = cubeMesh();
  for (const hair::SurfacePoint& point : hair::sampleSurface(cube, 200, 5, {0, 2, 0}, 0.5)) {
    EXPECT_NEAR(point.position.y, 1.0, 1e-12); // only the top face faces +y within 60 degrees
    EXPECT_EQ(point.normal, glm::dvec3(0, 1, 0));
  }
  EXPECT_TRUE(hair::sampleSurface(cube, 10, 5, {0, 1, 0}, 1.5).empty()); // nothing qualifies
}

// ---- The Sintel asset in ../shared ----

TEST(SintelAsset, HairRootsLieOnTheHeadMesh) {
  // tests/ is <repo>/tests and the assets live in <repo>/../shared/assets.
  fs::path assets = fs::path(__FILE__).parent_path().parent_path().parent_path() / "shared" / "assets" / "sintel_lite";
  if (!fs::exists(assets / "sintel_hair.tfx") || !fs::exists(assets / "sintel_head.glb"))
    GTEST_SKIP() << "../shared/assets not found: no " << (assets / "sintel_hair.tfx") << " or sintel_head.glb";
  StrandFile hairFile;
  Mesh head;
  std::string error;
  ASSERT_TRUE(hair::loadStrandFile((assets / "sintel_hair.tfx").string(), hairFile, error)) << error;
  ASSERT_TRUE(hair::loadGltf((assets / "sintel_head.glb").string(), head, error)) << error;
  ASSERT_EQ(hairFile.strands.size(), 228u);
  ASSERT_EQ(head.positions.size(), 3046u);
  for (const auto& strand : hairFile.strands)
    ASSERT_EQ(strand.size(), 32u);
  for (const auto& strand : hairFile.strands)
    for (glm::dvec3 p : strand)
      ASSERT_TRUE(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z));
  for (glm::vec3 p : head.positions)
    ASSERT_TRUE(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z));
  // Measured (centimetres, the files' unit): every root is within 0.93 of the head's surface (mean
  // 0.28), and within 2.28 of a mesh vertex (mean 0.87; the scalp's triangles are up to 5.2 across).
  // Every root is pinned (w = 0) and no other vertex is.
  double worstToSurface = 0.0;
  for (size_t s = 0; s < hairFile.strands.size(); ++s) {
    worstToSurface = std::max(worstToSurface, distanceToMesh(head, hairFile.strands[s][0]));
    EXPECT_EQ(hairFile.inverseMasses[s][0], 0.0f) << "strand " << s;
  }
  EXPECT_LT(worstToSurface, 1.5) << "a root is off the head";
}

} // namespace
