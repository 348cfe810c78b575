// PNG files: writes are atomic (a temporary file renamed into place), so a failed run leaves no
// half-written image; reads serve the reference-image tests.
#pragma once
#include "resources.h"

#include <cstdint>
#include <string>
#include <vector>

namespace vk {

struct Rgba8Image {
  uint32_t width = 0;
  uint32_t height = 0;
  std::vector<uint8_t> texels; // width * height * 4, rows top to bottom
};

bool writePng(const std::string& path, const Rgba8Image& image, std::string& error);

// The file a write to `path` replaces: where `path` is a symbolic link, the file it finally names
// (which need not exist yet). The temporary file goes beside it and is renamed over it, so a link
// stays a link and its target gets the new content, as a plain write through the link would.
std::string writeTarget(const std::string& path);
// The temporary file renamed over `target`: beside it, so the rename stays on one file system.
std::string temporaryFor(const std::string& target);

bool readPng(const std::string& path, Rgba8Image& image, std::string& error);

// Copies an RGBA8 image in TRANSFER_SRC_OPTIMAL layout to the host, and waits.
Rgba8Image downloadImage(const Context& context, const Image& image);

} // namespace vk
