// Shared pieces of the wire format (docs/wire-format.md): little-endian 16-bit run codes, pixels as
// raw bytes, the error a decoder raises, and a cursor that walks a region's pixels in wire order.
#pragma once

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <span>
#include <stdexcept>
#include <string>
#include <type_traits>

#include "sortlast/comm/communicator.hpp"
#include "sortlast/image/half.hpp"
#include "sortlast/image/image.hpp"
#include "sortlast/image/over_rgba8.hpp"
#include "sortlast/image/region.hpp"

namespace sortlast {

// Raised by every decoder for a message that does not fit the region it was promised.
class WireError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

inline constexpr std::int64_t kMaxRunLength = 65535;

// What decoding one message did.
struct Decoded {
  Rect bounds;              // a rectangle holding every non-blank pixel received
  std::int64_t pixels = 0;  // pixels combined into the image
};

// Room every bound below leaves for a rectangle header (of up to 4 fields of 8 bytes, and more).
inline constexpr std::size_t kHeaderRoom = 64;

// The most bytes of run codes for `pixels` pixels: at most pixels + 1 runs of 2 bytes, and 4
// bytes more for each run split at 65535.
constexpr std::size_t max_run_code_bytes(std::size_t pixels) { return 2 * (pixels + 1) + 4 * (pixels / 65535 + 1); }

inline void put_u16(Bytes& out, std::uint16_t v) {
  out.push_back(static_cast<std::byte>(v & 0xff));
  out.push_back(static_cast<std::byte>(v >> 8));
}

inline std::uint16_t get_u16(const std::byte* p) {
  return static_cast<std::uint16_t>(std::to_integer<unsigned>(p[0]) | (std::to_integer<unsigned>(p[1]) << 8));
}

// Appends `n` raw bytes: one copy, without first zero-filling the room as resize() would.
inline void put_bytes(Bytes& out, const void* data, std::size_t n) {
  if (n == 0) return;
  const auto* from = static_cast<const std::byte*>(data);
  out.insert(out.end(), from, from + n);
}

// How received pixels are combined with the pixels already in the image, under the operator of
// the pixel type (composite_pixels): for over, "in front" is the visibility order; for depth,
// where the order is rank order unless one is given, the pixel in front wins ties of depth.
enum class Combine {
  incoming_in_front,  // image = incoming over image (depth: nearest, incoming wins ties)
  incoming_behind,    // image = image over incoming (depth: nearest, image wins ties)
  replace,            // image = incoming (assembling the final image)
};

// Pixels travel as W, the wire pixel: by default the image's own pixel type P, or a compact one
// with the same channels (8-bit or half-float channels) while compositing stays in P.
template <class To, class From>
inline To convert_channel(From v) {
  if constexpr (std::is_same_v<To, From>) {
    return v;
  } else if constexpr (std::is_same_v<To, Half>) {
    return half_from_float(static_cast<float>(v));
  } else if constexpr (std::is_same_v<From, Half>) {
    return convert_channel<To>(float_from_half(v));
  } else if constexpr (std::is_same_v<To, std::uint8_t>) {
    const double x = !(v > From(0)) ? 0.0 : (v > From(1) ? 1.0 : static_cast<double>(v));  // NaN becomes 0
    return static_cast<std::uint8_t>(x * 255.0 + 0.5);
  } else if constexpr (std::is_same_v<From, std::uint8_t>) {
    return static_cast<To>(static_cast<float>(v) * (1.0f / 255.0f));
  } else {
    return static_cast<To>(v);
  }
}

template <class W, class P>
inline W to_wire(const P& p) {
  if constexpr (std::is_same_v<W, P>) {
    return p;
  } else {
    W w;
    for (int c = 0; c < P::channels; ++c) w.c[c] = convert_channel<typename W::channel_type>(p.c[c]);
    return w;
  }
}

// Reads one wire pixel at `src` (any alignment) as a P.
template <class P, class W>
inline P read_wire(const std::byte* src) {
  // Channel by channel: one memcpy of the whole pixel becomes a wide load that GCC then cannot
  // vectorise across pixels.
  using T = typename W::channel_type;
  W w;
  for (int c = 0; c < W::channels; ++c) std::memcpy(&w.c[c], src + c * sizeof(T), sizeof(T));
  if constexpr (std::is_same_v<W, P>) {
    return w;
  } else {
    P p;
    for (int c = 0; c < P::channels; ++c) p.c[c] = convert_channel<typename P::channel_type>(w.c[c]);
    return p;
  }
}

template <class P, class W, Combine mode>
inline void combine_pixel(P& dst, const std::byte* src) {
  const P in = read_wire<P, W>(src);
  if constexpr (mode == Combine::incoming_in_front) dst = composite_pixels(in, dst);
  else if constexpr (mode == Combine::incoming_behind) dst = composite_pixels(dst, in);
  else dst = in;
}

// Combines `span.count` wire pixels starting at `src` into the image pixels of `span`. The
// contiguous case is a loop of its own so that the compiler can vectorise it.
template <class P, class W, Combine mode>
inline void combine_span(P* image, const Span& span, const std::byte* src) {
  P* dst = image + span.start;
  const auto n = static_cast<std::size_t>(span.count);
  if constexpr (is_rgba8<P> && std::is_same_v<W, P> &&
                (mode == Combine::incoming_in_front || mode == Combine::incoming_behind)) {
    if (span.step == 1) return over_rgba8(dst, src, n, mode == Combine::incoming_in_front);
  }
  if (span.step == 1) {
    for (std::size_t i = 0; i < n; ++i) combine_pixel<P, W, mode>(dst[i], src + i * sizeof(W));
  } else {
    for (std::size_t i = 0; i < n; ++i, dst += span.step) combine_pixel<P, W, mode>(*dst, src + i * sizeof(W));
  }
}

// As combine_span, but the pixels the message is combined with are read from `base` (another
// buffer of the image's size, at the same indices) and the image's own pixels of `span`, stale,
// are overwritten: out of place, the same bits as copying `base` in first and combining there.
template <class P, class W, Combine mode>
inline void combine_span_from(P* image, const P* base, const Span& span, const std::byte* src) {
  P* dst = image + span.start;
  const P* under = base + span.start;
  const auto n = static_cast<std::size_t>(span.count);
  if constexpr (mode == Combine::replace) {
    return combine_span<P, W, mode>(image, span, src);
  } else if constexpr (is_rgba8<P> && std::is_same_v<W, P>) {
    if (span.step == 1) {
      std::copy(under, under + n, dst);
      return over_rgba8(dst, src, n, mode == Combine::incoming_in_front);
    }
  }
  const auto combined = [](const P& below, const std::byte* at) {
    const P in = read_wire<P, W>(at);
    return mode == Combine::incoming_in_front ? composite_pixels(in, below) : composite_pixels(below, in);
  };
  if (span.step == 1) {
    for (std::size_t i = 0; i < n; ++i) dst[i] = combined(under[i], src + i * sizeof(W));
  } else {
    for (std::size_t i = 0; i < n; ++i, dst += span.step, under += span.step) *dst = combined(*under, src + i * sizeof(W));
  }
}

// Combines the wire pixels at `src` into the pixels of `span`, with the image's own pixels or,
// when `base` is not null, those of `base` (combine_span_from).
template <class P, class W>
inline void combine_span(P* image, const Span& span, const std::byte* src, Combine mode, const P* base = nullptr) {
  if (base) {
    switch (mode) {
      case Combine::incoming_in_front: return combine_span_from<P, W, Combine::incoming_in_front>(image, base, span, src);
      case Combine::incoming_behind: return combine_span_from<P, W, Combine::incoming_behind>(image, base, span, src);
      case Combine::replace: return combine_span<P, W, Combine::replace>(image, span, src);
    }
  }
  switch (mode) {
    case Combine::incoming_in_front: return combine_span<P, W, Combine::incoming_in_front>(image, span, src);
    case Combine::incoming_behind: return combine_span<P, W, Combine::incoming_behind>(image, span, src);
    case Combine::replace: return combine_span<P, W, Combine::replace>(image, span, src);
  }
}

// Copies the pixels of `span` from `base` (a buffer of the image's size) into `image`. A
// contiguous span of "over" pixels goes block by block (kBlankBlock pixels): a block that is
// blank in both is left as it is, read but not written. Mostly blank images (the rounds'
// regions of a sparse subimage, whose working image is mostly blank too) so cost a read of
// each, not a read, a write and the write's fetch of the destination.
template <class P>
inline void copy_span(P* image, const P* base, const Span& span) {
  if (span.step == 1) {
    const P* from = base + span.start;
    P* to = image + span.start;
    std::int64_t i = 0;
    if constexpr (operator_of<P> == Operator::over) {
      constexpr std::int64_t block = kBlankBlock<P>;
      for (; i + block <= span.count; i += block)
        if (!all_blank(from + i, block) || !all_blank(to + i, block)) std::copy(from + i, from + i + block, to + i);
    }
    std::copy(from + i, from + span.count, to + i);
    return;
  }
  for (std::int64_t i = 0, at = span.start; i < span.count; ++i, at += span.step) image[at] = base[at];
}

// Appends the pixels of `span` to `out`, as W. Converted or strided pixels go through a small
// buffer on the stack, so that the message is written once (no zero fill first).
template <class W, class P>
inline void put_span(Bytes& out, const P* image, const Span& span) {
  if (std::is_same_v<W, P> && span.step == 1)
    return put_bytes(out, image + span.start, static_cast<std::size_t>(span.count) * sizeof(P));
  constexpr std::int64_t kChunk = 64;
  W chunk[kChunk];
  const P* src = image + span.start;
  for (std::int64_t done = 0; done < span.count;) {
    const std::int64_t n = std::min(kChunk, span.count - done);
    for (std::int64_t i = 0; i < n; ++i, src += span.step) chunk[i] = to_wire<W>(*src);
    put_bytes(out, chunk, static_cast<std::size_t>(n) * sizeof(W));
    done += n;
  }
}

// Appends the pixels of every span of `spans` to `out`, in order, as W.
template <class W, class P>
inline void put_spans(Bytes& out, const P* image, std::span<const Span> spans) {
  for (const Span& s : spans) put_span<W>(out, image, s);
}

// Appends the pixels of `region` inside `clip`, as W.
template <class W, class Img>
inline void put_region(Bytes& out, const Img& image, const Region& region, const Rect& clip) {
  out.reserve(out.size() + static_cast<std::size_t>(pixel_count(region, clip, image.width())) * sizeof(W));
  for_each_span(region, clip, image.width(), [&](const Span& s) { put_span<W>(out, image.data(), s); });
}

// Combines wire pixels, laid out one after the other, into the pixels of `region` inside `clip`
// (with those of `base` instead of the image's own when not null: combine_span_from).
template <class P, class W>
inline void combine_region(const std::byte* src, Image<P>& image, const Region& region, const Rect& clip, Combine mode,
                           const P* base = nullptr) {
  for_each_span(region, clip, image.width(), [&](const Span& s) {
    combine_span<P, W>(image.data(), s, src, mode, base);
    src += static_cast<std::size_t>(s.count) * sizeof(W);
  });
}

// Walks the pixels of a region inside a clip rectangle in wire order, a run at a time: skip(n)
// passes over n pixels, take(n, f) calls f(span) for the spans holding the next n pixels.
// Callers must not ask for more pixels than remain (decoders check the run sums first).
class RegionCursor {
 public:
  RegionCursor(const Region& region, const Rect& clip, std::int64_t image_width)
      : region_(region), clip_(intersect(region.rect, clip)), width_(image_width), y_(clip_.y0 - 1) {
    next_row();
  }

  void skip(std::int64_t n) {
    while (n > 0) {
      if (span_.count == 0) throw WireError("run lengths run past the end of the region");
      const std::int64_t k = std::min(n, span_.count - used_);
      used_ += k;
      n -= k;
      if (used_ == span_.count) next_row();
    }
  }

  template <class F>
  void take(std::int64_t n, F&& f) {
    while (n > 0) {
      if (span_.count == 0) throw WireError("run lengths run past the end of the region");
      const std::int64_t k = std::min(n, span_.count - used_);
      f(Span{span_.start + used_ * span_.step, k, span_.step});
      used_ += k;
      n -= k;
      if (used_ == span_.count) next_row();
    }
  }

 private:
  void next_row() {
    used_ = 0;
    span_ = {};
    while (span_.count == 0 && ++y_ < clip_.y1) span_ = row_span(region_, width_, y_, clip_.x0, clip_.x1);
  }

  Region region_;
  Rect clip_;
  std::int64_t width_;
  std::int64_t y_;
  Span span_{};
  std::int64_t used_ = 0;
};

}  // namespace sortlast
