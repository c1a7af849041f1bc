#include "sortlast/annotate/legend.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <stdexcept>

#include "sortlast/annotate/font.hpp"

namespace sortlast {

std::string format_tick(double value, double resolution, bool scientific) {
  if (!(resolution > 0) || !std::isfinite(value)) throw std::invalid_argument("format_tick: bad value or resolution");
  if (std::abs(value) <= resolution / 2) return "0";
  char text[64];
  for (int digits = 0; digits <= 17; ++digits) {
    std::snprintf(text, sizeof text, scientific ? "%.*e" : "%.*f", digits, value);
    if (std::abs(std::strtod(text, nullptr) - value) <= resolution / 2) break;
  }
  std::string out = text;
  if (const std::size_t e = out.find('e'); e != std::string::npos) {  // "1.5e+06" -> "1.5e6"
    std::string exponent = out.substr(e + 1);
    const bool negative = exponent[0] == '-';
    exponent.erase(0, exponent.find_first_not_of("+-0"));
    out = out.substr(0, e) + "e" + (negative ? "-" : "") + (exponent.empty() ? "0" : exponent);
  }
  return out;
}

std::vector<LegendTick> legend_ticks(double lo, double hi) {
  if (!std::isfinite(lo) || !std::isfinite(hi) || lo > hi)
    throw std::invalid_argument("legend: range " + std::to_string(lo) + ", " + std::to_string(hi) +
                                " is not finite and increasing");
  const double magnitude = std::max(std::abs(lo), std::abs(hi));
  const bool scientific = magnitude >= 1e5 || (magnitude > 0 && magnitude < 1e-3);
  if (lo == hi) return {{lo, format_tick(lo, magnitude > 0 ? magnitude * 1e-6 : 1, scientific)}};
  const double span = hi - lo;
  if (!std::isfinite(span))  // beyond double: the ends only
    return {{lo, format_tick(lo, magnitude * 1e-4, true)}, {hi, format_tick(hi, magnitude * 1e-4, true)}};
  // The inner ticks of the first (smallest) step that leaves at most three.
  std::vector<double> inner;
  double step = 0;
  const double decade = std::pow(10.0, std::floor(std::log10(span)) - 2);
  for (int power = 0; power < 6; ++power) {
    for (const double mantissa : {1.0, 2.0, 2.5, 5.0}) {
      step = mantissa * decade * std::pow(10.0, power);
      inner.clear();
      for (double k = std::ceil((lo + 0.35 * step) / step); k * step < hi - 0.35 * step && inner.size() <= 3; ++k)
        inner.push_back(k * step);
      if (inner.size() <= 3) break;
    }
    if (inner.size() <= 3) break;
  }
  std::vector<LegendTick> ticks{{lo, format_tick(lo, span * 1e-4, scientific)}};
  for (const double v : inner) ticks.push_back({v, format_tick(v, step * 1e-3, scientific)});
  ticks.push_back({hi, format_tick(hi, span * 1e-4, scientific)});
  return ticks;
}

namespace {

constexpr float kPanelOpacity = 0.6f;    // the dark panel behind everything
constexpr float kFrameOpacity = 0.6f;    // the light frame around the bar and the NaN swatch
constexpr float kStripBack = 0.15f;      // the opacity profile's empty part
constexpr float kStripFill = 0.85f;      // and its filled part

int scaled(double size, double factor, int at_least) {
  return std::max(at_least, static_cast<int>(std::lround(size * factor)));
}

float clamp01(float v) { return v > 0 ? (v < 1 ? v : 1) : 0; }  // NaN -> 0

void check_spec(const LegendSpec& spec) {
  if (spec.colours.empty()) throw std::invalid_argument("legend: no colours");
  if (!std::isfinite(spec.lo) || !std::isfinite(spec.hi) || spec.lo > spec.hi)
    throw std::invalid_argument("legend: range " + std::to_string(spec.lo) + ", " + std::to_string(spec.hi) +
                                " is not finite and increasing");
}

// The spec's colour at fraction t of [lo, hi], interpolated linearly, channels clamped.
std::array<float, 4> colour_at(const LegendSpec& spec, double t) {
  const std::size_t n = spec.colours.size();
  const double at = std::clamp(t, 0.0, 1.0) * static_cast<double>(n - 1);
  const std::size_t i = std::min(n - 1, static_cast<std::size_t>(at));
  const std::size_t j = std::min(n - 1, i + 1);
  const auto f = static_cast<float>(at - static_cast<double>(i));
  std::array<float, 4> c{};
  for (std::size_t k = 0; k < 4; ++k) {
    const float a = clamp01(spec.colours[i][k]), b = clamp01(spec.colours[j][k]);
    c[k] = f == 0 ? a : a + (b - a) * f;
  }
  return c;
}

// The text `text` cut to at most `max_width` pixels, ending in an ellipsis when cut.
std::u32string fitted(const Font& font, std::u32string text, std::int64_t max_width) {
  if (font.text_width(text) <= max_width) return text;
  while (!text.empty() && font.text_width(text + U"\u2026") > max_width) text.pop_back();
  return text.empty() ? text : text + U"\u2026";
}

struct BuiltLegend {
  LegendLayout layout;
  std::unique_ptr<Font> font;
  std::vector<std::u32string> texts;  // layout.labels' texts as code points
  float max_opacity = 0;
};

BuiltLegend build_legend(std::int64_t width, std::int64_t height, const LegendSpec& spec) {
  check_spec(spec);
  BuiltLegend built;
  LegendLayout& out = built.layout;
  if (width <= 0 || height <= 0) return built;
  const double side = static_cast<double>(std::min(width, height));
  out.font_pixels = scaled(side, 1 / 25.6, 8);
  built.font = std::make_unique<Font>(annotation_font_path(), out.font_pixels);
  const Font& font = *built.font;
  const double em = out.font_pixels;
  const int cap = out.cap_height = font.cap_height();
  const int margin = scaled(side, 0.025, 2), pad = scaled(em, 0.5, 3), bar_width = scaled(em, 0.9, 4);
  const int tick_length = scaled(em, 0.3, 2), label_gap = scaled(em, 0.25, 2), frame = 1;
  const int half_cap = (cap + 1) / 2;
  for (const auto& c : spec.colours) built.max_opacity = std::max(built.max_opacity, clamp01(c[3]));
  const bool strip = spec.show_opacity && built.max_opacity > 0;
  const int strip_width = strip ? scaled(em, 0.35, 2) : 0, strip_gap = strip ? scaled(em, 0.2, 1) : 0;

  const std::vector<LegendTick> ticks = legend_ticks(spec.lo, spec.hi);
  std::int64_t label_width = spec.nan_colour ? font.text_width(U"NaN") : 0;
  for (const auto& t : ticks) label_width = std::max(label_width, font.text_width(decode_utf8(t.label)));
  const std::int64_t content_width =
      strip_width + strip_gap + frame + bar_width + frame + tick_length + label_gap + label_width;
  const std::u32string title =
      fitted(font, decode_utf8(spec.title),
             std::max<std::int64_t>(content_width, static_cast<std::int64_t>(0.45 * static_cast<double>(width)) - 2 * pad));
  const std::int64_t box_width = pad + std::max(content_width, font.text_width(title)) + pad;
  const std::int64_t title_height = title.empty() ? 0 : cap + font.descent() + std::max(half_cap, pad / 2);
  const std::int64_t nan_height = spec.nan_colour ? half_cap + pad / 2 + frame + bar_width + frame : 0;
  const std::int64_t around_bar = pad + title_height + half_cap + frame + frame + half_cap + nan_height + pad;
  const std::int64_t bar_height =
      std::min<std::int64_t>(std::lround(0.4 * static_cast<double>(height)), height - 2 * margin - around_bar);
  if (bar_height < 2 * cap + 2 || box_width > width - 2 * margin) return BuiltLegend{};

  Rect& box = out.box;
  box.x0 = spec.placement == LegendPlacement::right ? width - margin - box_width : margin;
  box.x1 = box.x0 + box_width;
  box.y1 = height - margin;
  box.y0 = box.y1 - (around_bar + bar_height);
  const std::int64_t strip_x = box.x0 + pad;
  out.bar.x0 = strip_x + strip_width + strip_gap + frame;
  out.bar.x1 = out.bar.x0 + bar_width;
  out.bar.y0 = box.y0 + pad + title_height + half_cap + frame;
  out.bar.y1 = out.bar.y0 + bar_height;
  if (strip) out.opacity_strip = {strip_x, out.bar.y0, strip_x + strip_width, out.bar.y1};

  // The ticks' labels, lo and hi always, an inner one where it keeps clear of its neighbours.
  out.tick_x1 = out.bar.x1 + frame + tick_length;
  const std::int64_t label_x = out.tick_x1 + label_gap;
  const auto row_of = [&](double v) {
    if (spec.hi == spec.lo) return (out.bar.y0 + out.bar.y1) / 2;
    const double t = (v - spec.lo) / (spec.hi - spec.lo);
    return out.bar.y1 - 1 - static_cast<std::int64_t>(std::lround(t * static_cast<double>(bar_height - 1)));
  };
  const std::int64_t clearance = std::lround(1.5 * cap), hi_row = row_of(spec.hi);
  for (std::size_t i = 0; i < ticks.size(); ++i) {
    const std::int64_t row = row_of(ticks[i].value);
    const bool end = i == 0 || i + 1 == ticks.size();
    if (!end && (out.labels.back().row - row < clearance || row - hi_row < clearance)) continue;
    out.labels.push_back({row, label_x, row + cap / 2, ticks[i].label, true});
    built.texts.push_back(decode_utf8(ticks[i].label));
  }
  if (!title.empty()) {
    out.labels.push_back({0, box.x0 + pad, box.y0 + pad + cap, spec.title});
    built.texts.push_back(title);
  }
  if (spec.nan_colour) {
    const std::int64_t y0 = out.bar.y1 + frame + half_cap + pad / 2 + frame;
    out.nan_swatch = {out.bar.x0, y0, out.bar.x1, y0 + bar_width};
    out.labels.push_back({0, label_x, y0 + bar_width / 2 + cap / 2, "NaN"});
    built.texts.push_back(U"NaN");
  }
  return built;
}

// `over(x, y, r, g, b, a)` composites the premultiplied colour (r, g, b, a) over pixel (x, y).
template <class Over>
void paint(const BuiltLegend& built, const LegendSpec& spec, Over&& over) {
  const LegendLayout& l = built.layout;
  const auto fill = [&](const Rect& r, float v, float a) {
    for (std::int64_t y = r.y0; y < r.y1; ++y)
      for (std::int64_t x = r.x0; x < r.x1; ++x) over(x, y, v * a, v * a, v * a, a);
  };
  const auto outline = [&](const Rect& r) {  // one pixel around r
    fill({r.x0 - 1, r.y0 - 1, r.x1 + 1, r.y0}, 1, kFrameOpacity);
    fill({r.x0 - 1, r.y1, r.x1 + 1, r.y1 + 1}, 1, kFrameOpacity);
    fill({r.x0 - 1, r.y0, r.x0, r.y1}, 1, kFrameOpacity);
    fill({r.x1, r.y0, r.x1 + 1, r.y1}, 1, kFrameOpacity);
  };
  fill(l.box, 0, kPanelOpacity);

  const Rect& bar = l.bar;
  const double rows = static_cast<double>(std::max<std::int64_t>(1, bar.height() - 1));
  for (std::int64_t y = bar.y0; y < bar.y1; ++y) {
    const std::array<float, 4> c = colour_at(spec, static_cast<double>(bar.y1 - 1 - y) / rows);
    for (std::int64_t x = bar.x0; x < bar.x1; ++x) over(x, y, c[0], c[1], c[2], 1.0f);
    if (!l.opacity_strip.empty()) {  // filled from the bar's side, the last pixel partly
      const Rect& s = l.opacity_strip;
      const float filled = c[3] / built.max_opacity * static_cast<float>(s.width());
      for (std::int64_t x = s.x0; x < s.x1; ++x) {
        const float cover = std::clamp(filled - static_cast<float>(s.x1 - 1 - x), 0.0f, 1.0f);
        const float a = kStripBack + (kStripFill - kStripBack) * cover;
        over(x, y, a, a, a, a);
      }
    }
  }
  outline(bar);
  if (!l.nan_swatch.empty()) {
    const auto& c = *spec.nan_colour;
    const Rect& s = l.nan_swatch;
    for (std::int64_t y = s.y0; y < s.y1; ++y)
      for (std::int64_t x = s.x0; x < s.x1; ++x) over(x, y, clamp01(c[0]), clamp01(c[1]), clamp01(c[2]), 1.0f);
    outline(s);
  }
  const std::int64_t thickness = std::max(1, l.font_pixels / 15);
  for (std::size_t i = 0; i < l.labels.size(); ++i) {
    const LegendLayout::Label& label = l.labels[i];
    if (label.tick) fill({bar.x1 + 1, label.row - thickness / 2, l.tick_x1, label.row - thickness / 2 + thickness}, 1, 1);
    built.font->draw(built.texts[i], label.x, label.baseline,
                     [&](std::int64_t x, std::int64_t y, float cover) { over(x, y, cover, cover, cover, cover); });
  }
}

}  // namespace

LegendLayout legend_layout(std::int64_t width, std::int64_t height, const LegendSpec& spec) {
  return build_legend(width, height, spec).layout;
}

bool draw_legend(float* rgba_premultiplied, std::int64_t width, std::int64_t height, const LegendSpec& spec) {
  const BuiltLegend built = build_legend(width, height, spec);
  const Rect& box = built.layout.box;
  if (box.empty()) return false;
  paint(built, spec, [&](std::int64_t x, std::int64_t y, float r, float g, float b, float a) {
    if (x < box.x0 || x >= box.x1 || y < box.y0 || y >= box.y1) return;
    float* p = rgba_premultiplied + (y * width + x) * 4;
    const float keep = 1 - a;
    p[0] = r + keep * p[0];
    p[1] = g + keep * p[1];
    p[2] = b + keep * p[2];
    p[3] = a + keep * p[3];
  });
  return true;
}

bool draw_legend_rgb8(std::uint8_t* rgb, std::int64_t width, std::int64_t height, const LegendSpec& spec) {
  const BuiltLegend built = build_legend(width, height, spec);
  const Rect& box = built.layout.box;
  if (box.empty()) return false;
  paint(built, spec, [&](std::int64_t x, std::int64_t y, float r, float g, float b, float a) {
    if (x < box.x0 || x >= box.x1 || y < box.y0 || y >= box.y1) return;
    std::uint8_t* p = rgb + (y * width + x) * 3;
    const float keep = 1 - a, src[3] = {r, g, b};
    for (int k = 0; k < 3; ++k)
      p[k] = static_cast<std::uint8_t>(std::lround(std::clamp(src[k] * 255.0f + keep * p[k], 0.0f, 255.0f)));
  });
  return true;
}

}  // namespace sortlast
