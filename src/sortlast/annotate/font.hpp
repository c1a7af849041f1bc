// Text set in a TrueType font through FreeType, as antialiased coverage per pixel: what the
// legend's numbers and title are drawn with.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <string_view>

namespace sortlast {

// The font file annotations use: $SORTLAST_FONT when it is set and not empty, else the DejaVu Sans
// (fonts-dejavu-core) found when sortlast was configured.
std::filesystem::path annotation_font_path();

// The code points of UTF-8 `text`; a malformed byte becomes U+FFFD.
std::u32string decode_utf8(std::string_view text);

class Font {
 public:
  // Opens the font file at `path` at `pixel_size` (>= 1) pixels per em. Throws
  // std::runtime_error "font <path>: <problem>" when the file is missing or not a font.
  Font(const std::filesystem::path& path, int pixel_size);
  ~Font();
  Font(const Font&) = delete;
  Font& operator=(const Font&) = delete;

  // Pixels from the baseline to the top of a capital H, and to the top of the tallest glyphs
  // (ascent) and below the baseline (descent, positive), as the font's hinted metrics give them.
  int cap_height() const { return cap_height_; }
  int ascent() const { return ascent_; }
  int descent() const { return descent_; }
  // The advance width of `text` in pixels, the pen starting at 0.
  std::int64_t text_width(std::u32string_view text) const;
  // Calls plot(x, y, coverage) for each pixel `text` covers (coverage in (0, 1], antialiased),
  // the pen starting at x on the baseline row `baseline` (y grows downwards). Glyphs the font
  // lacks are drawn as its missing-glyph box.
  void draw(std::u32string_view text, std::int64_t x, std::int64_t baseline,
            const std::function<void(std::int64_t, std::int64_t, float)>& plot) const;

 private:
  struct FreeType;
  std::unique_ptr<FreeType> ft_;
  int cap_height_ = 0, ascent_ = 0, descent_ = 0;
};

}  // namespace sortlast
