// libFuzzer target for the five wire decoders (full, rect, rle, brc, auto), every pixel format and
// every wire format (native, half, rgba8; the depth format rgbaz32 travels native only), over the regions of wire_cases.hpp. Decode mode checks what docs/wire-format.md promises of a decoder: it either
// refuses the message with WireError and leaves the image as it was, or accepts it and changes no
// pixel outside the promised region. Round-trip mode encodes an image made from the input and
// checks that decoding gives it back. Any other exception, a sanitizer report or a broken promise
// is a crash.
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <span>
#include <vector>

#include "sortlast/composite/wire_pixel.hpp"
#include "sortlast/encode/encoding.hpp"
#include "wire_cases.hpp"

namespace sortlast::fuzz {
namespace {

[[noreturn]] void broken(const char* promise) {
  std::fprintf(stderr, "fuzz_wire: broken promise: %s\n", promise);
  std::abort();
}

// The checks below are not under test: keep coverage instrumentation (and its cost) out of them.
#if defined(__clang__)
#define SORTLAST_FUZZ_HELPER __attribute__((no_sanitize("coverage")))
#else
#define SORTLAST_FUZZ_HELPER
#endif

SORTLAST_FUZZ_HELPER bool in_region(const Region& region, std::int64_t width, std::int64_t x, std::int64_t y) {
  const Rect& r = region.rect;
  if (x < r.x0 || x >= r.x1 || y < r.y0 || y >= r.y1) return false;
  const std::int64_t i = y * width + x;
  return ((i - region.phase) % region.stride + region.stride) % region.stride == 0;
}

// For each pixel of the case's image, whether it belongs to the region: worked out here from the
// definition in region.hpp, independently of the library's row_span(), once per case.
SORTLAST_FUZZ_HELPER const std::vector<bool>& region_mask(const RegionCase& rc) {
  static std::vector<bool> masks[kRegionCases.size()];
  std::vector<bool>& mask = masks[&rc - kRegionCases.data()];
  if (mask.empty()) {
    mask.resize(static_cast<std::size_t>(rc.width * rc.height));
    for (std::int64_t y = 0; y < rc.height; ++y)
      for (std::int64_t x = 0; x < rc.width; ++x)
        mask[static_cast<std::size_t>(y * rc.width + x)] = in_region(rc.region, rc.width, x, y);
  }
  return mask;
}

// True when the two pixels hold the same bytes, or are both blank (0 and -0 are both blank).
template <class P>
SORTLAST_FUZZ_HELPER bool same_pixel(const P& a, const P& b) {
  return std::memcmp(&a, &b, sizeof(P)) == 0 || (is_blank(a) && is_blank(b));
}

template <class P>
SORTLAST_FUZZ_HELPER bool same_bytes(const Image<P>& a, const Image<P>& b) {
  return a.pixels().size() == b.pixels().size() &&
         std::memcmp(a.data(), b.data(), a.pixels().size() * sizeof(P)) == 0;
}

// A receiver's image before decoding: a fixed pattern with blank pixels among it, made once per
// pixel type and case.
template <class P>
SORTLAST_FUZZ_HELPER const Image<P>& receiver_image(const RegionCase& rc) {
  static Image<P> images[kRegionCases.size()];
  Image<P>& image = images[&rc - kRegionCases.data()];
  if (image.pixel_count() == 0) {
    image = Image<P>(rc.width, rc.height);
    for (std::int64_t i = 0; i < image.pixel_count(); ++i) {
      if (i % 3 == 0) continue;
      P& p = image.data()[i];
      for (int c = 0; c < P::channels; ++c) {
        using T = typename P::channel_type;
        if constexpr (std::is_integral_v<T>) p.c[c] = static_cast<T>((i * 7 + c * 31) % 200);
        else p.c[c] = static_cast<T>(static_cast<double>((i * 7 + c * 31) % 200) / 256.0);
      }
    }
  }
  return image;
}

// Aborts unless `after` equals `before` on every pixel outside the case's region.
template <class P>
SORTLAST_FUZZ_HELPER void check_outside_unchanged(const RegionCase& rc, const Image<P>& before, const Image<P>& after) {
  const std::vector<bool>& mask = region_mask(rc);
  for (std::size_t i = 0; i < mask.size(); ++i)
    if (!mask[i] && std::memcmp(&before.data()[i], &after.data()[i], sizeof(P)) != 0)
      broken("an accepted message changed a pixel outside its region");
}

// Aborts unless `got` holds, in the region, what `source` becomes through the wire (`expect`),
// and blank pixels elsewhere.
template <class P, class F>
SORTLAST_FUZZ_HELPER void check_round_trip(const RegionCase& rc, const Image<P>& source, const Image<P>& got,
                                           F&& expect) {
  const std::vector<bool>& mask = region_mask(rc);
  for (std::size_t i = 0; i < mask.size(); ++i) {
    const P want = mask[i] ? expect(source.data()[i]) : P{};
    if (!same_pixel(got.data()[i], want)) broken("decoding an encoded region did not give it back");
  }
}

template <class P, class W>
void decode_message(EncodingKind kind, const RegionCase& rc, Combine mode, std::span<const std::byte> message) {
  const Image<P>& before = receiver_image<P>(rc);
  Image<P> image = before;
  Decoded d;
  try {
    d = decode<W>(kind, message, image, rc.region, mode);
  } catch (const WireError&) {
    if (!same_bytes(image, before)) broken("a refused message changed the image");
    return;
  }
  check_outside_unchanged(rc, before, image);
  if (d.pixels < 0 || d.pixels > pixel_count(rc.region, rc.width)) broken("more pixels combined than the region holds");
}

// What pixel `p` becomes after travelling as a W.
template <class P, class W>
P through_wire(const P& p) {
  const W w = to_wire<W>(p);
  std::byte bytes[sizeof(W)];
  std::memcpy(bytes, &w, sizeof(W));
  return read_wire<P, W>(bytes);
}

template <class P, class W>
void round_trip(EncodingKind kind, const RegionCase& rc, std::span<const std::byte> data) {
  // The input's bytes become the first pixels of the image; the rest stay blank.
  Image<P> source(rc.width, rc.height);
  const std::size_t n = std::min(data.size(), source.pixels().size() * sizeof(P));
  if (n > 0) std::memcpy(static_cast<void*>(source.data()), data.data(), n);
  // The rectangle encodings need a rectangle holding every non-blank pixel; it need not be tight.
  Rect bounds = bounding_rect(source);
  if (data.size() % 2 == 1 && !bounds.empty())
    bounds = intersect(Rect{bounds.x0 - 1, bounds.y0 - 1, bounds.x1 + 2, bounds.y1 + 1}, source.bounds());
  Bytes message;
  encode<W>(kind, source, rc.region, bounds, message);
  Image<P> got(rc.width, rc.height);
  try {
    decode<W>(kind, message, got, rc.region, Combine::replace);
  } catch (const WireError& e) {
    std::fprintf(stderr, "fuzz_wire: %s\n", e.what());
    broken("a decoder refused what its encoder wrote");
  }
  check_round_trip(rc, source, got, [](const P& p) { return through_wire<P, W>(p); });
}

}  // namespace
}  // namespace sortlast::fuzz

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace sortlast;
  using namespace sortlast::fuzz;
  if (size < 2) return 0;
  const WireChoice choice = parse_choice(data[0], data[1]);
  const auto rest = std::as_bytes(std::span(data + 2, size - 2));
  visit_format(choice.format, [&](auto pixel) {
    using P = decltype(pixel);
    if (choice.wire == WireFormat::half && std::is_same_v<typename P::channel_type, std::uint8_t>) return;
    visit_wire<P>(choice.wire, [&](auto wire_pixel) {
      using W = decltype(wire_pixel);
      if (choice.round_trip) round_trip<P, W>(choice.encoding, *choice.region, rest);
      else decode_message<P, W>(choice.encoding, *choice.region, choice.combine, rest);
    });
  });
  return 0;
}
