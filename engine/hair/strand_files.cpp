// Readers and writers for TressFX `.tfx` and Cem Yuksel `.hair` strand files (docs/FORMATS.md).
// The readers first validate the whole header against the file size (every count and offset, in
// 64-bit arithmetic, with a cap on the total vertex count so a hostile header cannot make us
// allocate gigabytes), then read with memcpy (the files promise no alignment), checking each
// position is finite. Nothing is written to `out` unless the whole file is good.
#include "strand_files.h"

#include <algorithm>
#include <bit>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <sstream>

#include <unistd.h>

namespace hair {
namespace {

static_assert(std::endian::native == std::endian::little, "the strand formats are little-endian; add byte swaps");

constexpr size_t kTfxHeaderBytes = 160; // 8 fields and 32 reserved uint32s
constexpr size_t kHairHeaderBytes = 128;
constexpr uint32_t kHairSegmentsBit = 1, kHairPointsBit = 2, kHairThicknessBit = 4, kHairTransparencyBit = 8,
                   kHairColorBit = 16;

uint32_t readU32(const uint8_t* bytes) {
  uint32_t value;
  std::memcpy(&value, bytes, sizeof value);
  return value;
}

float readF32(const uint8_t* bytes) {
  float value;
  std::memcpy(&value, bytes, sizeof value);
  return value;
}

uint16_t readU16(const uint8_t* bytes) {
  uint16_t value;
  std::memcpy(&value, bytes, sizeof value);
  return value;
}

template <typename T> void append(std::vector<uint8_t>& bytes, T value) {
  uint8_t raw[sizeof(T)];
  std::memcpy(raw, &value, sizeof(T));
  bytes.insert(bytes.end(), raw, raw + sizeof(T));
}

bool fail(std::string& error, const std::string& name, const std::string& message) {
  error = name + ": " + message;
  return false;
}

// True when `count` elements of `elementBytes` starting at `offset` end inside a file of `size`.
bool fitsInFile(uint64_t offset, uint64_t count, uint64_t elementBytes, uint64_t size) {
  if (offset > size) return false;
  return count <= (size - offset) / elementBytes;
}

// The message for an array that does not fit: "<count> x <n> bytes at <field> <offset> runs past the end".
std::string pastTheEnd(const std::string& what, uint64_t elementBytes, const std::string& where, uint64_t offset,
                       uint64_t size) {
  std::ostringstream message;
  message << "header: " << what << " x " << elementBytes << " bytes " << where << " " << offset
          << " runs past the end of the file (" << size << " bytes)";
  return message.str();
}

std::string vertexLimitMessage(const std::string& what, uint64_t vertices) {
  return "header: " + what + " = " + std::to_string(vertices) + " vertices is more than the limit of " +
         std::to_string(kMaxStrandFileVertices);
}

// Reads three floats at `bytes`; false (with the strand and vertex named) if any is NaN or Inf.
bool readPosition(const uint8_t* bytes, size_t strand, size_t vertex, const std::string& name, glm::dvec3& position,
                  std::string& error) {
  position = glm::dvec3(readF32(bytes), readF32(bytes + 4), readF32(bytes + 8));
  if (std::isfinite(position.x) && std::isfinite(position.y) && std::isfinite(position.z)) return true;
  std::ostringstream message;
  message << "strand " << strand << ", vertex " << vertex << ": position (" << position.x << ", " << position.y << ", "
          << position.z << ") is not finite";
  return fail(error, name, message.str());
}

// ---- TressFX ----

struct TfxHeader {
  float version;
  uint32_t numHairStrands, numVerticesPerStrand, offsetVertexPosition;
  uint32_t offsetStrandUV, offsetVertexUV, offsetStrandThickness, offsetVertexColor;
};

TfxHeader readTfxHeader(const uint8_t* data) {
  TfxHeader header;
  header.version = readF32(data + 0);
  header.numHairStrands = readU32(data + 4);
  header.numVerticesPerStrand = readU32(data + 8);
  header.offsetVertexPosition = readU32(data + 12);
  header.offsetStrandUV = readU32(data + 16);
  header.offsetVertexUV = readU32(data + 20);
  header.offsetStrandThickness = readU32(data + 24);
  header.offsetVertexColor = readU32(data + 28);
  return header;
}

// The optional arrays are not read, but a header pointing them past the end is still corrupt.
bool checkTfxOptionalArrays(const TfxHeader& header, uint64_t size, const std::string& name, std::string& error) {
  uint64_t vertices = uint64_t(header.numHairStrands) * header.numVerticesPerStrand;
  struct Array {
    uint32_t offset;
    uint64_t count;
    uint64_t elementBytes;
    const char* countName;
    const char* offsetName;
  } arrays[] = {
      {header.offsetStrandUV, header.numHairStrands, 8, "numHairStrands", "offsetStrandUV"},
      {header.offsetVertexUV, vertices, 8, "numHairStrands x numVerticesPerStrand", "offsetVertexUV"},
      {header.offsetStrandThickness, header.numHairStrands, 4, "numHairStrands", "offsetStrandThickness"},
      {header.offsetVertexColor, vertices, 16, "numHairStrands x numVerticesPerStrand", "offsetVertexColor"},
  };
  for (const Array& array : arrays) {
    if (array.offset != 0 && !fitsInFile(array.offset, array.count, array.elementBytes, size))
      return fail(
          error, name,
          pastTheEnd(array.countName, array.elementBytes, std::string("at ") + array.offsetName, array.offset, size));
  }
  return true;
}

bool checkTfxHeader(const TfxHeader& header, uint64_t size, const std::string& name, std::string& error) {
  if (!std::isfinite(header.version))
    return fail(error, name, "header: version is not a finite number (the file is not a TressFX file?)");
  if (header.numHairStrands == 0) return fail(error, name, "header: numHairStrands is 0: no strands");
  if (header.numVerticesPerStrand == 0) return fail(error, name, "header: numVerticesPerStrand is 0");
  if (header.numVerticesPerStrand == 1)
    return fail(error, name, "header: numVerticesPerStrand is 1, so strand 0 has 1 vertex; a strand needs at least 2");
  uint64_t vertices = uint64_t(header.numHairStrands) * header.numVerticesPerStrand;
  if (vertices > kMaxStrandFileVertices)
    return fail(error, name, vertexLimitMessage("numHairStrands x numVerticesPerStrand", vertices));
  if (header.offsetVertexPosition < kTfxHeaderBytes)
    return fail(error, name,
                "header: offsetVertexPosition " + std::to_string(header.offsetVertexPosition) + " points into the " +
                    std::to_string(kTfxHeaderBytes) + "-byte header");
  if (!fitsInFile(header.offsetVertexPosition, vertices, 16, size))
    return fail(error, name,
                pastTheEnd("numHairStrands x numVerticesPerStrand", 16, "at offsetVertexPosition",
                           header.offsetVertexPosition, size));
  return checkTfxOptionalArrays(header, size, name, error);
}

// ---- Cem Yuksel .hair ----

struct HairHeader {
  uint32_t strandCount, pointCount, flags, defaultSegments;
};

// Byte offsets of the arrays the flags say are present, in file order (0 where absent).
struct HairLayout {
  uint64_t segments = 0, points = 0, end = 0;
};

std::string printableMagic(const uint8_t* bytes) {
  std::string text;
  for (int i = 0; i < 4; ++i) {
    char c = char(bytes[i]);
    if (std::isprint(static_cast<unsigned char>(c))) {
      text += c;
    } else {
      char escaped[8];
      std::snprintf(escaped, sizeof escaped, "\\x%02x", bytes[i]);
      text += escaped;
    }
  }
  return text;
}

// Lays the present arrays out after the header and checks each against the file size.
bool layOutHair(const HairHeader& header, uint64_t size, const std::string& name, HairLayout& layout,
                std::string& error) {
  struct Array {
    uint32_t bit;
    uint64_t count;
    uint64_t elementBytes;
    const char* countName;
    const char* arrayName;
  } arrays[] = {
      {kHairSegmentsBit, header.strandCount, 2, "number of strands", "segments"},
      {kHairPointsBit, header.pointCount, 12, "number of points", "points"},
      {kHairThicknessBit, header.pointCount, 4, "number of points", "thickness"},
      {kHairTransparencyBit, header.pointCount, 4, "number of points", "transparency"},
      {kHairColorBit, header.pointCount, 12, "number of points", "colour"},
  };
  uint64_t offset = kHairHeaderBytes;
  for (const Array& array : arrays) {
    if (!(header.flags & array.bit)) continue;
    if (!fitsInFile(offset, array.count, array.elementBytes, size))
      return fail(error, name,
                  pastTheEnd(array.countName, array.elementBytes,
                             "of the " + std::string(array.arrayName) + " array at offset", offset, size));
    if (array.bit == kHairSegmentsBit) layout.segments = offset;
    if (array.bit == kHairPointsBit) layout.points = offset;
    offset += array.count * array.elementBytes;
  }
  layout.end = offset;
  return true;
}

bool checkHairHeader(const uint8_t* data, const HairHeader& header, const std::string& name, std::string& error) {
  if (std::memcmp(data, "HAIR", 4) != 0)
    return fail(error, name, "header: magic is \"" + printableMagic(data) + "\", not \"HAIR\"");
  if (header.strandCount == 0) return fail(error, name, "header: number of strands is 0: no strands");
  if (header.pointCount > kMaxStrandFileVertices)
    return fail(error, name, vertexLimitMessage("number of points", header.pointCount));
  if (!(header.flags & kHairPointsBit))
    return fail(error, name,
                "header: flags " + std::to_string(header.flags) +
                    " have no points array (bit 2), so the file stores no positions");
  if (header.flags & kHairSegmentsBit) return true;
  if (header.defaultSegments == 0)
    return fail(error, name,
                "header: no segments array and the default segments per strand is 0, so strand 0 has 1 vertex; a "
                "strand needs at least 2");
  uint64_t expected = uint64_t(header.strandCount) * (uint64_t(header.defaultSegments) + 1);
  if (expected != header.pointCount) {
    std::ostringstream message;
    message << "header: no segments array, so " << header.strandCount << " strands x (default segments "
            << header.defaultSegments << " + 1) = " << expected << " points, but the number of points is "
            << header.pointCount;
    return fail(error, name, message.str());
  }
  return true;
}

// Each strand's point count: from the segments array (checked: every strand at least 2 points,
// and they add up to the header's count) or from the default.
bool hairStrandLengths(const uint8_t* data, const HairHeader& header, const HairLayout& layout, const std::string& name,
                       std::vector<uint32_t>& lengths, std::string& error) {
  if (!(header.flags & kHairSegmentsBit)) {
    lengths.assign(header.strandCount, header.defaultSegments + 1);
    return true;
  }
  lengths.resize(header.strandCount); // the range check bounds this by the file size
  uint64_t total = 0;
  for (uint32_t strand = 0; strand < header.strandCount; ++strand) {
    uint32_t segments = readU16(data + layout.segments + 2 * uint64_t(strand));
    if (segments == 0)
      return fail(error, name,
                  "segments array: strand " + std::to_string(strand) +
                      " has 0 segments (1 vertex); a strand needs at least 2");
    lengths[strand] = segments + 1;
    total += segments + 1;
  }
  if (total != header.pointCount) {
    std::ostringstream message;
    message << "segments array: the strands' segments + 1 add up to " << total
            << " points, but the header's number of points is " << header.pointCount;
    return fail(error, name, message.str());
  }
  return true;
}

} // namespace

std::string lowercaseExtension(const std::string& path) {
  std::string extension = std::filesystem::path(path).extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char c) { return char(std::tolower(c)); });
  return extension;
}

bool parseTfx(const uint8_t* data, size_t size, const std::string& name, StrandFile& out, std::string& error) {
  if (size < kTfxHeaderBytes)
    return fail(error, name,
                "header: the file is " + std::to_string(size) + " bytes, shorter than the " +
                    std::to_string(kTfxHeaderBytes) + "-byte TressFX header");
  TfxHeader header = readTfxHeader(data);
  if (!checkTfxHeader(header, size, name, error)) return false;

  StrandFile file;
  file.strands.resize(header.numHairStrands);
  file.inverseMasses.resize(header.numHairStrands);
  const uint8_t* vertexBytes = data + header.offsetVertexPosition;
  for (uint32_t strand = 0; strand < header.numHairStrands; ++strand) {
    file.strands[strand].resize(header.numVerticesPerStrand);
    file.inverseMasses[strand].resize(header.numVerticesPerStrand);
    for (uint32_t vertex = 0; vertex < header.numVerticesPerStrand; ++vertex) {
      const uint8_t* bytes = vertexBytes + 16 * (uint64_t(strand) * header.numVerticesPerStrand + vertex);
      if (!readPosition(bytes, strand, vertex, name, file.strands[strand][vertex], error)) return false;
      float inverseMass = readF32(bytes + 12);
      if (!std::isfinite(inverseMass) || inverseMass < 0.0f)
        return fail(error, name,
                    "strand " + std::to_string(strand) + ", vertex " + std::to_string(vertex) + ": inverse mass (w) " +
                        (inverseMass < 0.0f ? "is negative" : "is not finite"));
      file.inverseMasses[strand][vertex] = inverseMass;
    }
  }
  out = std::move(file);
  return true;
}

bool parseHair(const uint8_t* data, size_t size, const std::string& name, StrandFile& out, std::string& error) {
  if (size < kHairHeaderBytes)
    return fail(error, name,
                "header: the file is " + std::to_string(size) + " bytes, shorter than the " +
                    std::to_string(kHairHeaderBytes) + "-byte .hair header");
  HairHeader header = {readU32(data + 4), readU32(data + 8), readU32(data + 12), readU32(data + 16)};
  HairLayout layout;
  std::vector<uint32_t> lengths;
  if (!checkHairHeader(data, header, name, error) || !layOutHair(header, size, name, layout, error) ||
      !hairStrandLengths(data, header, layout, name, lengths, error))
    return false;

  StrandFile file;
  file.strands.resize(header.strandCount);
  uint64_t point = 0;
  for (uint32_t strand = 0; strand < header.strandCount; ++strand) {
    file.strands[strand].resize(lengths[strand]);
    for (uint32_t vertex = 0; vertex < lengths[strand]; ++vertex, ++point) {
      if (!readPosition(data + layout.points + 12 * point, strand, vertex, name, file.strands[strand][vertex], error))
        return false;
    }
  }
  out = std::move(file);
  return true;
}

bool loadStrandFile(const std::string& path, StrandFile& out, std::string& error) {
  std::string extension = lowercaseExtension(path);
  if (extension != ".tfx" && extension != ".hair")
    return fail(error, path, "unknown strand file extension \"" + extension + "\" (expected .tfx or .hair)");
  std::vector<uint8_t> bytes;
  if (!readFileBytes(path, bytes, error)) return false;
  if (extension == ".tfx") return parseTfx(bytes.data(), bytes.size(), path, out, error);
  return parseHair(bytes.data(), bytes.size(), path, out, error);
}

bool writeTfx(const std::string& path, const StrandFile& file, std::string& error) {
  uint64_t vertexCount = file.strands.empty() ? 0 : file.strands[0].size();
  bool haveMasses = !file.inverseMasses.empty();
  if (haveMasses && file.inverseMasses.size() != file.strands.size())
    return fail(error, path, "writeTfx: inverseMasses has a different strand count from strands");
  for (size_t strand = 0; strand < file.strands.size(); ++strand) {
    if (file.strands[strand].size() != vertexCount)
      return fail(error, path,
                  "writeTfx: strand " + std::to_string(strand) + " has " + std::to_string(file.strands[strand].size()) +
                      " vertices, strand 0 has " + std::to_string(vertexCount) + " (tfx needs them all the same)");
    if (haveMasses && file.inverseMasses[strand].size() != vertexCount)
      return fail(error, path, "writeTfx: inverseMasses of strand " + std::to_string(strand) + " has the wrong size");
  }
  if (file.strands.size() * vertexCount > kMaxStrandFileVertices)
    return fail(error, path, "writeTfx: too many vertices for a strand file");

  std::vector<uint8_t> bytes;
  append(bytes, 4.0f);
  append(bytes, uint32_t(file.strands.size()));
  append(bytes, uint32_t(vertexCount));
  append(bytes, uint32_t(kTfxHeaderBytes));
  bytes.resize(kTfxHeaderBytes, 0); // no UVs, thickness or colour; reserved words zero
  for (size_t strand = 0; strand < file.strands.size(); ++strand) {
    for (size_t vertex = 0; vertex < vertexCount; ++vertex) {
      glm::vec3 position = file.strands[strand][vertex];
      float inverseMass = haveMasses ? file.inverseMasses[strand][vertex] : (vertex == 0 ? 0.0f : 1.0f);
      append(bytes, position.x);
      append(bytes, position.y);
      append(bytes, position.z);
      append(bytes, inverseMass);
    }
  }
  return writeFileBytes(path, bytes, error);
}

bool writeHair(const std::string& path, const StrandFile& file, std::string& error) {
  uint64_t pointCount = 0;
  bool uniform = true;
  for (size_t strand = 0; strand < file.strands.size(); ++strand) {
    size_t vertices = file.strands[strand].size();
    if (vertices == 0 || vertices > 65536)
      return fail(error, path,
                  "writeHair: strand " + std::to_string(strand) + " has " + std::to_string(vertices) +
                      " vertices (.hair stores 1 to 65536)");
    uniform = uniform && vertices == file.strands[0].size();
    pointCount += vertices;
  }
  if (pointCount > kMaxStrandFileVertices) return fail(error, path, "writeHair: too many vertices for a strand file");

  std::vector<uint8_t> bytes = {'H', 'A', 'I', 'R'};
  append(bytes, uint32_t(file.strands.size()));
  append(bytes, uint32_t(pointCount));
  append(bytes, uniform ? kHairPointsBit : (kHairSegmentsBit | kHairPointsBit));
  append(bytes, uint32_t(uniform && !file.strands.empty() ? file.strands[0].size() - 1 : 0));
  append(bytes, 1.0f); // default thickness
  append(bytes, 0.0f); // default transparency
  for (int channel = 0; channel < 3; ++channel)
    append(bytes, 1.0f); // default colour
  const char info[] = "Strands";
  bytes.insert(bytes.end(), info, info + sizeof info);
  bytes.resize(kHairHeaderBytes, 0);
  if (!uniform) {
    for (const auto& strand : file.strands)
      append(bytes, uint16_t(strand.size() - 1));
  }
  for (const auto& strand : file.strands) {
    for (glm::vec3 position : strand) {
      append(bytes, position.x);
      append(bytes, position.y);
      append(bytes, position.z);
    }
  }
  return writeFileBytes(path, bytes, error);
}

const char* specialFileKind(std::filesystem::file_type type) {
  switch (type) {
  case std::filesystem::file_type::none:
  case std::filesystem::file_type::not_found:
  case std::filesystem::file_type::regular:
  case std::filesystem::file_type::directory: return nullptr;
  case std::filesystem::file_type::character: return "a character device";
  case std::filesystem::file_type::block: return "a block device";
  case std::filesystem::file_type::fifo: return "a FIFO";
  case std::filesystem::file_type::socket: return "a socket";
  default: return "a special file";
  }
}

std::string whyNotAFileToRead(const std::string& path) {
  std::error_code ignored; // a path that is not there: opening it says so
  std::filesystem::file_type type = std::filesystem::status(path, ignored).type();
  if (type == std::filesystem::file_type::directory) return "is a directory";
  bool device = type == std::filesystem::file_type::character || type == std::filesystem::file_type::block;
  return device ? std::string("not a regular file (") + specialFileKind(type) + ")" : ""; // a FIFO is read
}

bool readFileBytes(const std::string& path, std::vector<uint8_t>& bytes, std::string& error) {
  if (std::string why = whyNotAFileToRead(path); !why.empty()) return fail(error, path, "cannot read: " + why);
  std::unique_ptr<FILE, int (*)(FILE*)> file(std::fopen(path.c_str(), "rb"), &std::fclose);
  if (!file) return fail(error, path, std::string("cannot open: ") + std::strerror(errno));
  bytes.clear();
  uint8_t chunk[1 << 16];
  size_t got;
  while ((got = std::fread(chunk, 1, sizeof chunk, file.get())) > 0)
    bytes.insert(bytes.end(), chunk, chunk + got);
  if (std::ferror(file.get())) return fail(error, path, std::string("cannot read: ") + std::strerror(errno));
  return true;
}

bool writeFileBytes(const std::string& path, const std::vector<uint8_t>& bytes, std::string& error) {
  std::string partial = path + ".partial-" + std::to_string(getpid());
  FILE* file = std::fopen(partial.c_str(), "wb");
  if (!file) return fail(error, path, std::string("cannot create: ") + std::strerror(errno));
  bool written = std::fwrite(bytes.data(), 1, bytes.size(), file) == bytes.size();
  written = (std::fclose(file) == 0) && written;
  if (!written || std::rename(partial.c_str(), path.c_str()) != 0) {
    std::string reason = std::strerror(errno);
    std::remove(partial.c_str());
    return fail(error, path, "cannot write: " + reason);
  }
  return true;
}

} // namespace hair
