// The vocabulary of encode/: the kinds of encoding and of wire pixel, each kind's properties in
// one table. Adding an encoding means one enumerator, one table row here and its struct in the
// Encodings list (encoding.hpp); static_asserts refuse a table or list that misses a kind or
// lists them out of enumerator order.
#pragma once

#include <array>
#include <cstddef>
#include <string_view>

namespace sortlast {

enum class EncodingKind {
  full,             // every pixel of the region
  rect,             // the bounding rectangle of the non-blank pixels, then every pixel inside it
  run_length,       // blank/non-blank run lengths, then the non-blank pixels
  rect_run_length,  // bounding rectangle, then run lengths inside it, then the non-blank pixels
  adaptive,         // `auto`: per message the smaller of rect and rect_run_length
  count             // not a kind: the number of kinds (keep it last)
};

struct EncodingTraits {
  EncodingKind kind;
  std::string_view name;  // as users type it: `<schedule>-<name>`
  bool uses_rect;         // sends a bounding rectangle, so the sender must track one
  bool writes_blank;      // the receiver may write blank pixels (all of a region or a rectangle)
};

inline constexpr std::size_t kEncodingKindCount = static_cast<std::size_t>(EncodingKind::count);

inline constexpr std::array<EncodingTraits, kEncodingKindCount> kEncodingTraits{{
    {EncodingKind::full, "full", false, true},
    {EncodingKind::rect, "br", true, true},
    {EncodingKind::run_length, "rle", false, false},
    {EncodingKind::rect_run_length, "brc", true, false},
    {EncodingKind::adaptive, "auto", true, true},
}};

// How pixels travel: as the compositing format itself, or narrower (compositing stays in the
// compositing format; only the wire is narrowed, and its rounding is the price).
enum class WireFormat {
  native,  // the compositing pixel as it is
  half,    // 16-bit IEEE half floats per channel
  rgba8,   // 8-bit channels (for GA images too: intensity and opacity as 8 bits)
  count    // not a format: the number of formats (keep it last)
};

struct WireFormatTraits {
  WireFormat format;
  std::string_view name;  // as users type it after --wire
};

inline constexpr std::size_t kWireFormatCount = static_cast<std::size_t>(WireFormat::count);

inline constexpr std::array<WireFormatTraits, kWireFormatCount> kWireFormatTraits{{
    {WireFormat::native, "native"},
    {WireFormat::half, "half"},
    {WireFormat::rgba8, "rgba8"},
}};

namespace detail {

// True when row i of `table` describes enumerator i and has a name (a missing row is
// value-initialised: enumerator 0 and an empty name).
template <class Table, class Key>
constexpr bool rows_in_enumerator_order(const Table& table, Key Table::value_type::*key) {
  for (std::size_t i = 0; i < table.size(); ++i)
    if (static_cast<std::size_t>(table[i].*key) != i || table[i].name.empty()) return false;
  return true;
}

}  // namespace detail

static_assert(detail::rows_in_enumerator_order(kEncodingTraits, &EncodingTraits::kind),
              "kEncodingTraits needs one row per EncodingKind, in enumerator order");
static_assert(detail::rows_in_enumerator_order(kWireFormatTraits, &WireFormatTraits::format),
              "kWireFormatTraits needs one row per WireFormat, in enumerator order");

// The properties of `kind` (which must not be EncodingKind::count).
constexpr const EncodingTraits& traits(EncodingKind kind) { return kEncodingTraits[static_cast<std::size_t>(kind)]; }
constexpr const WireFormatTraits& traits(WireFormat wire) { return kWireFormatTraits[static_cast<std::size_t>(wire)]; }

constexpr std::string_view encoding_name(EncodingKind kind) { return traits(kind).name; }
constexpr std::string_view wire_format_name(WireFormat wire) { return traits(wire).name; }

// True for the encodings that send a bounding rectangle (and so need the sender to track one).
constexpr bool uses_rect(EncodingKind kind) { return traits(kind).uses_rect; }

// True for the encodings whose decoders write blank pixels into the receiver's image.
constexpr bool writes_blank(EncodingKind kind) { return traits(kind).writes_blank; }

}  // namespace sortlast
