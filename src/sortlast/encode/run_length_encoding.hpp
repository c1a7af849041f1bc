// Encoding `run_length` (the paper's BSLC encoding): the region's pixels in wire order as
// alternating runs of blank and non-blank pixels, starting with a blank run (possibly of length
// zero). Each run length is a uint16; a run longer than 65535 is written as 65535, 0, rest...
// (a zero-length run of the other kind in between). The codes cover exactly the region's pixel
// count, and are followed by the non-blank pixels in order.
//
// The run-length core here also serves `rect_run_length`, which applies it inside a rectangle.
#pragma once

#include <vector>

#include "sortlast/encode/encoding_kind.hpp"
#include "sortlast/encode/wire.hpp"

namespace sortlast {

namespace detail {

inline void put_run(Bytes& out, std::int64_t length) {
  while (length > kMaxRunLength) {
    put_u16(out, static_cast<std::uint16_t>(kMaxRunLength));
    put_u16(out, 0);
    length -= kMaxRunLength;
  }
  put_u16(out, static_cast<std::uint16_t>(length));
}

// Appends to `codes` the run lengths of the pixels of `region` inside `clip`, and to `runs` the
// image spans of the non-blank runs (so that their pixels can be appended after the codes
// straight from the image, in one copy); returns the number of non-blank pixels.
template <class Img>
std::int64_t scan_runs(const Img& image, const Region& region, const Rect& clip, Bytes& codes,
                       std::vector<Span>& runs) {
  std::int64_t count = 0;
  bool blank_run = true;
  std::int64_t run = 0;
  const auto* pixels = image.data();
  for_each_span(region, clip, image.width(), [&](const Span& s) {
    // Find where each run ends with the block searches; a non-blank run's pixels are only
    // noted here.
    const auto* p = pixels + s.start;
    for (std::int64_t i = 0; i < s.count;) {
      const auto* at = p + i * s.step;
      const std::int64_t left = s.count - i;
      const std::int64_t n = blank_run ? first_nonblank(at, left, s.step) : first_blank(at, left, s.step);
      if (!blank_run && n > 0) {
        runs.push_back(Span{s.start + i * s.step, n, s.step});
        count += n;
      }
      run += n;
      i += n;
      if (i < s.count) {
        put_run(codes, run);
        blank_run = !blank_run;
        run = 0;
      }
    }
  });
  if (run > 0) put_run(codes, run);
  return count;
}

// Appends codes then non-blank pixels for the pixels of `region` inside `clip`.
template <class W, class Img>
void encode_runs(const Img& image, const Region& region, const Rect& clip, Bytes& out) {
  thread_local std::vector<Span> runs;
  runs.clear();
  const std::int64_t count = scan_runs(image, region, clip, out, runs);
  out.reserve(out.size() + static_cast<std::size_t>(count) * sizeof(W));
  put_spans<W>(out, image.data(), runs);
}

// Checks the codes at the front of `body` against the region's `count` pixels and returns the
// number of code bytes and of non-blank pixels. Throws WireError for codes that run short, run
// past the region, or a body whose pixel bytes do not match.
template <class W>
void check_runs(std::span<const std::byte> body, std::int64_t count, std::size_t& code_bytes, std::int64_t& nonblank) {
  std::int64_t covered = 0;
  std::size_t at = 0;
  bool blank_run = true;
  nonblank = 0;
  while (covered < count) {
    if (at + 2 > body.size())
      throw WireError("run lengths end after " + std::to_string(covered) + " of " + std::to_string(count) + " pixels");
    const std::int64_t run = get_u16(body.data() + at);
    at += 2;
    covered += run;
    if (!blank_run) nonblank += run;
    blank_run = !blank_run;
  }
  if (covered != count)
    throw WireError("run lengths cover " + std::to_string(covered) + " pixels but the region holds " + std::to_string(count));
  const std::size_t pixel_bytes = body.size() - at;
  if (pixel_bytes != static_cast<std::size_t>(nonblank) * sizeof(W))
    throw WireError("run lengths promise " + std::to_string(nonblank) + " non-blank pixels of " + std::to_string(sizeof(W)) +
                    " bytes but " + std::to_string(pixel_bytes) + " bytes follow");
  code_bytes = at;
}

// Combines the runs of `body` (already checked) into the pixels of `region` inside `clip`.
// With `base` (not null), the pixels are combined with those of `base` and the blank runs copy
// them (combine_span_from).
template <class W, class P>
void combine_runs(std::span<const std::byte> body, std::size_t code_bytes, Image<P>& image, const Region& region,
                  const Rect& clip, Combine mode, const P* base = nullptr) {
  RegionCursor cursor(region, clip, image.width());
  const std::byte* src = body.data() + code_bytes;
  bool blank_run = true;
  for (std::size_t at = 0; at < code_bytes; at += 2, blank_run = !blank_run) {
    const std::int64_t run = get_u16(body.data() + at);
    if (blank_run && !base) {
      cursor.skip(run);
    } else if (blank_run) {
      cursor.take(run, [&](const Span& s) { copy_span(image.data(), base, s); });
    } else {
      cursor.take(run, [&](const Span& s) {
        combine_span<P, W>(image.data(), s, src, mode, base);
        src += static_cast<std::size_t>(s.count) * sizeof(W);
      });
    }
  }
}

}  // namespace detail

struct RunLengthEncoding {
  static constexpr EncodingKind kind = EncodingKind::run_length;

  // Appends the message for all pixels of `region`, as wire pixels W (no bounds needed).
  template <class W, class Img>
  static void encode(const Img& image, const Region& region, const Rect& /*bounds*/, Bytes& out) {
    detail::encode_runs<W>(image, region, region.rect, out);
  }
  template <class W, class Img>
  static void encode(const Img& image, const Region& region, Bytes& out) {
    encode<W>(image, region, Rect{}, out);
  }

  // The longest message for `pixels` pixels of `wire_bytes` each.
  static constexpr std::size_t max_bytes(std::size_t pixels, std::size_t wire_bytes) {
    return kHeaderRoom + pixels * wire_bytes + max_run_code_bytes(pixels);
  }

  // Combines the message into `region` of `image`; returns the region's rectangle and the
  // number of pixels combined (the non-blank ones). Throws WireError when the codes or the
  // length do not fit the region. With `base`, as combine_span_from: every pixel of the region
  // is written.
  template <class W, class P>
  static Decoded decode(std::span<const std::byte> message, Image<P>& image, const Region& region, Combine mode,
                        const P* base = nullptr) {
    std::size_t code_bytes = 0;
    std::int64_t nonblank = 0;
    detail::check_runs<W>(message, pixel_count(region, image.width()), code_bytes, nonblank);
    detail::combine_runs<W>(message, code_bytes, image, region, region.rect, mode, base);
    return {region.rect, nonblank};
  }
};

}  // namespace sortlast
