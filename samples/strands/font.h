// A tiny bitmap font for the plot writer: 5x8-pixel glyphs for printable ASCII (32..126), drawn by
// hand for this project. Rows 0..6 hold capitals and digits (row 6 is the baseline), row 7 holds
// descenders; each glyph is laid out in a 6x10 cell so text needs no kerning or line spacing rules.
#pragma once
#include <cstdint>
#include <string>

namespace app {

constexpr int glyphWidth = 5;   // pixels of a glyph's bit row, before scaling
constexpr int glyphHeight = 8;  // rows, descender row included
constexpr int glyphAdvance = 6; // horizontal cell: one blank column between glyphs
constexpr int lineAdvance = 10; // vertical cell: two blank rows between lines

// The glyph's 8 bit rows, top to bottom; bit 4 is the leftmost column. Characters outside 32..126
// get the glyph for '?'.
const uint8_t* glyphRows(char character);
inline bool glyphPixel(char character, int column, int row) {
  return (glyphRows(character)[row] >> (glyphWidth - 1 - column)) & 1;
}

// Width and height in pixels of one line of `text` drawn at `scale`, without the trailing gap.
inline int textWidth(const std::string& text, int scale) {
  return text.empty() ? 0 : (int(text.size()) * glyphAdvance - 1) * scale;
}
inline int textHeight(int scale) {
  return glyphHeight * scale;
}

} // namespace app
