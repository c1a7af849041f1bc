// The colour legend (`--legend`): a vertical colour bar with the range's numbers on a dark
// translucent panel, drawn by rank 0 into the final image, as ParaView's scalar bar is.
//
//   +----------------+    the title (optional, e.g. the array name)
//   | density        |
//   | ▌██ - 255      |    ▌  the opacity profile (optional): its width at a row is that value's
//   | ▌██            |       opacity over the largest opacity, so its shape is the opacity curve
//   | ▌██ - 200      |    ██ the colour bar, opaque: the spec's colours, lo at the bottom row,
//   | ▌██ - 100      |       hi at the top row, linear in between
//   | ▌██ - 0        |    -  ticks at 3 to 5 rounded values, lo and hi included
//   |  ██  NaN       |    the NaN colour's swatch (optional)
//   +----------------+
//
// Sizes scale with the image's smaller side s: the text is s/25.6 pixels per em (15 px at 384,
// a capital 11 px tall), never below 8. An image too small to hold the legend gets none.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "sortlast/image/rect.hpp"

namespace sortlast {

enum class LegendPlacement { right, left };  // at the image's lower right or lower left corner

struct LegendSpec {
  // Unpremultiplied RGBA, channels in [0, 1] (clamped), evenly spaced over [lo, hi], the first
  // at lo and the last at hi; at least one. Colours are interpolated linearly between them.
  std::vector<std::array<float, 4>> colours;
  double lo = 0, hi = 1;  // finite, lo <= hi
  std::string title;      // UTF-8; none when empty
  std::optional<std::array<float, 3>> nan_colour;
  LegendPlacement placement = LegendPlacement::right;
  bool show_opacity = true;  // the opacity profile beside the bar (none when every alpha is 0)
};

struct LegendTick {
  double value = 0;
  std::string label;
};

// `value` as a label: the fewest digits that put it within resolution / 2 of its true value, in
// fixed notation ("0.25", "255") or, with `scientific`, as "1.5e6" / "-2e-5"; "0" for any value
// within resolution / 2 of zero. `resolution` > 0.
std::string format_tick(double value, double resolution, bool scientific);

// The ticks of a bar over [lo, hi] (finite, lo <= hi), from lo up: lo, multiples of the largest
// step of 1, 2, 2.5 or 5 times a power of ten that leaves at most 3 of them strictly inside and
// none within 0.35 steps of an end, then hi. lo and hi are labelled to 1/10000 of the range, the
// inner ticks exactly. Scientific notation for all when the larger magnitude is >= 1e5 or below
// 1e-3. lo == hi gives the one tick lo.
std::vector<LegendTick> legend_ticks(double lo, double hi);

// Where a legend lies in a width x height image (row 0 at the top), with the ticks it shows at
// their rows. Everything drawn lies inside `box`; an empty box means the image is too small and
// draw_legend draws nothing. Throws std::invalid_argument for a spec without colours or with lo,
// hi not finite or decreasing, std::runtime_error naming the font file when it cannot be read.
struct LegendLayout {
  Rect box;            // the panel
  Rect bar;            // the colour bar: row bar.y1 - 1 shows lo, row bar.y0 hi
  Rect opacity_strip;  // empty when not shown
  Rect nan_swatch;     // empty without a NaN colour
  std::int64_t tick_x1 = 0;  // the ticks run from the bar's frame to column tick_x1 - 1
  int font_pixels = 0, cap_height = 0;
  struct Label {
    std::int64_t row = 0;  // the bar's row of the tick (the text is centred on it)
    std::int64_t x = 0;    // the text's left end, on the baseline
    std::int64_t baseline = 0;
    std::string text;
    bool tick = false;  // a tick's label (else the title or "NaN")
  };
  std::vector<Label> labels;  // the ticks', then the title's, then "NaN"
};
LegendLayout legend_layout(std::int64_t width, std::int64_t height, const LegendSpec& spec);

// Draws the legend of `spec` "over" a width x height image of premultiplied RGBA floats
// (sortlast's RGBA32 pixels, 4 floats each, row 0 at the top), touching no pixel outside
// legend_layout's box. Returns false, the image untouched, when the image is too small for it.
// Throws as legend_layout does.
bool draw_legend(float* rgba_premultiplied, std::int64_t width, std::int64_t height, const LegendSpec& spec);

// The same over 8-bit RGB, 3 bytes a pixel, row 0 at the top (the bytes display_rgb gives, which
// the PNG files and the movie are written from, for every pixel format).
bool draw_legend_rgb8(std::uint8_t* rgb, std::int64_t width, std::int64_t height, const LegendSpec& spec);

}  // namespace sortlast
