#include "sortlast/annotate/font.hpp"

#include <cstdlib>
#include <stdexcept>
#include <system_error>

#include <ft2build.h>
#include FT_FREETYPE_H

#ifndef SORTLAST_DEFAULT_FONT
#error "SORTLAST_DEFAULT_FONT (the path of DejaVuSans.ttf) is defined by annotate/CMakeLists.txt"
#endif

namespace sortlast {

std::filesystem::path annotation_font_path() {
  const char* chosen = std::getenv("SORTLAST_FONT");
  return chosen && *chosen ? std::filesystem::path(chosen) : std::filesystem::path(SORTLAST_DEFAULT_FONT);
}

std::u32string decode_utf8(std::string_view text) {
  std::u32string out;
  for (std::size_t i = 0; i < text.size();) {
    const auto lead = static_cast<unsigned char>(text[i]);
    const int extra = lead < 0x80 ? 0 : (lead >> 5) == 0x6 ? 1 : (lead >> 4) == 0xE ? 2 : (lead >> 3) == 0x1E ? 3 : -1;
    char32_t code = extra == 0 ? lead : extra == 1 ? lead & 0x1Fu : extra == 2 ? lead & 0x0Fu : lead & 0x07u;
    bool valid = extra >= 0 && i + static_cast<std::size_t>(extra) < text.size();
    for (int k = 1; valid && k <= extra; ++k) {
      const auto next = static_cast<unsigned char>(text[i + static_cast<std::size_t>(k)]);
      valid = (next & 0xC0u) == 0x80u;
      code = (code << 6) | (next & 0x3Fu);
    }
    if (!valid || code > 0x10FFFF || (code >= 0xD800 && code <= 0xDFFF)) {
      out.push_back(U'\uFFFD');
      ++i;
      continue;
    }
    out.push_back(code);
    i += static_cast<std::size_t>(extra) + 1;
  }
  return out;
}

struct Font::FreeType {
  FT_Library library = nullptr;
  FT_Face face = nullptr;
  ~FreeType() {
    if (face) FT_Done_Face(face);
    if (library) FT_Done_FreeType(library);
  }
};

namespace {

int pixels_of(FT_Pos value_26_6) { return static_cast<int>((value_26_6 + 32) >> 6); }

// The kerning between glyph `previous` and the next one `glyph` (26.6 pixels; 0 when either is
// missing or the face has none): what text_width and draw both add before a glyph.
FT_Pos kerning(FT_Face face, FT_UInt previous, FT_UInt glyph) {
  FT_Vector kern{};
  if (previous && glyph && FT_HAS_KERNING(face) &&
      FT_Get_Kerning(face, previous, glyph, FT_KERNING_DEFAULT, &kern) == 0)
    return kern.x;
  return 0;
}

}  // namespace

Font::Font(const std::filesystem::path& path, int pixel_size) : ft_(std::make_unique<FreeType>()) {
  const std::string what = "font " + path.string() + ": ";
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw std::runtime_error(what + "no such file (install fonts-dejavu-core, or set SORTLAST_FONT to a TrueType font)");
  if (pixel_size < 1) throw std::invalid_argument(what + "pixel size " + std::to_string(pixel_size) + " is below 1");
  if (FT_Init_FreeType(&ft_->library) != 0) throw std::runtime_error(what + "FreeType did not initialise");
  if (const FT_Error e = FT_New_Face(ft_->library, path.c_str(), 0, &ft_->face); e != 0)
    throw std::runtime_error(what + "not a font FreeType can read (FreeType error " + std::to_string(e) + ")");
  if (FT_Set_Pixel_Sizes(ft_->face, 0, static_cast<FT_UInt>(pixel_size)) != 0)
    throw std::runtime_error(what + "cannot be set at " + std::to_string(pixel_size) + " pixels");
  ascent_ = pixels_of(ft_->face->size->metrics.ascender);
  descent_ = -pixels_of(ft_->face->size->metrics.descender);
  cap_height_ = FT_Load_Char(ft_->face, 'H', FT_LOAD_DEFAULT) == 0 ? pixels_of(ft_->face->glyph->metrics.horiBearingY)
                                                                   : ascent_ * 3 / 4;
}

Font::~Font() = default;

std::int64_t Font::text_width(std::u32string_view text) const {
  FT_Pos pen = 0;
  FT_UInt previous = 0;
  for (const char32_t code : text) {
    const FT_UInt glyph = FT_Get_Char_Index(ft_->face, code);
    pen += kerning(ft_->face, previous, glyph);
    if (FT_Load_Glyph(ft_->face, glyph, FT_LOAD_DEFAULT) == 0) pen += ft_->face->glyph->advance.x;
    previous = glyph;
  }
  return pixels_of(pen);
}

void Font::draw(std::u32string_view text, std::int64_t x, std::int64_t baseline,
                const std::function<void(std::int64_t, std::int64_t, float)>& plot) const {
  FT_Pos pen = 0;  // 26.6 pixels from x
  FT_UInt previous = 0;
  for (const char32_t code : text) {
    const FT_UInt glyph = FT_Get_Char_Index(ft_->face, code);
    pen += kerning(ft_->face, previous, glyph);
    previous = glyph;
    if (FT_Load_Glyph(ft_->face, glyph, FT_LOAD_RENDER) != 0) continue;
    const FT_GlyphSlot slot = ft_->face->glyph;
    const FT_Bitmap& bitmap = slot->bitmap;
    if (bitmap.pixel_mode == FT_PIXEL_MODE_GRAY) {
      const std::int64_t left = x + pixels_of(pen) + slot->bitmap_left, top = baseline - slot->bitmap_top;
      const float levels = static_cast<float>(bitmap.num_grays > 1 ? bitmap.num_grays - 1 : 255);
      for (unsigned row = 0; row < bitmap.rows; ++row) {
        const unsigned char* line = bitmap.buffer + static_cast<std::ptrdiff_t>(row) * bitmap.pitch;
        for (unsigned col = 0; col < bitmap.width; ++col)
          if (line[col]) plot(left + col, top + row, static_cast<float>(line[col]) / levels);
      }
    }
    pen += slot->advance.x;
  }
}

}  // namespace sortlast
