// Hair strand files: TressFX `.tfx` and Cem Yuksel `.hair` (docs/FORMATS.md), read into plain
// strands in the file's own units, root first. Both are untrusted binary input, so every count and
// offset is checked against the file size in 64-bit arithmetic before anything is read or
// allocated, and a bad file gives one error naming the file, the field or byte offset, and what is
// wrong. The writers exist for tests and tools; they write what the readers read back bit-exactly.
#pragma once
#include <glm/glm.hpp>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace hair {

// Strands as a file stores them, in the file's units, root first.
struct StrandFile {
  std::vector<std::vector<glm::dvec3>> strands;
  // Per-vertex inverse mass where the format stores one (tfx: w; 0 = pinned), else empty.
  std::vector<std::vector<float>> inverseMasses;
};

// The most vertices a strand file may hold, all strands together. A header claiming more is
// rejected before anything is allocated.
constexpr uint64_t kMaxStrandFileVertices = uint64_t(1) << 26; // 67,108,864

// `name` is used in messages (normally the path).
bool parseTfx(const uint8_t* data, size_t size, const std::string& name, StrandFile& out, std::string& error);
bool parseHair(const uint8_t* data, size_t size, const std::string& name, StrandFile& out, std::string& error);

// The path's extension, its dot included, in lower case ("" where it has none): files are told
// apart by extension in any case.
std::string lowercaseExtension(const std::string& path);

// Picks the format by extension (.tfx, .hair, any case: lowercaseExtension).
bool loadStrandFile(const std::string& path, StrandFile& out, std::string& error);

// All strands must have the same vertex count (a tfx limit); w comes from inverseMasses when
// given, else 0 at the root and 1 elsewhere.
bool writeTfx(const std::string& path, const StrandFile& file, std::string& error);
// Writes a segments array only when the strands differ in length (else the header's default).
bool writeHair(const std::string& path, const StrandFile& file, std::string& error);

// Whole-file helpers shared by the asset loaders. Reading names the path and the OS's reason;
// writing goes through a temporary file renamed into place, so a failure leaves nothing behind.
bool readFileBytes(const std::string& path, std::vector<uint8_t>& bytes, std::string& error);
// What a file that is neither a regular file nor a folder is ("a character device", "a FIFO", ...),
// for the errors that refuse to read or replace one; nullptr for a regular file, a folder or none.
const char* specialFileKind(std::filesystem::file_type type);
// Why `path` is no file to read whole ("" when it may be): a folder, or a character or block
// device, which reads as nothing or without end (/dev/zero had been read until memory ran out). A
// FIFO is read.
std::string whyNotAFileToRead(const std::string& path);
bool writeFileBytes(const std::string& path, const std::vector<uint8_t>& bytes, std::string& error);

} // namespace hair
