// The pixels of an image of N pixels reordered once for the interleaved schedule (IceT does the
// same): by residue class of the linear index modulo S (a power of two), the classes in
// bit-reversed order of their residue, each class in increasing index. Every class modulo 2^k
// with 2^k dividing S is then one contiguous range of the reordered buffer, so the regions of
// the interleaved schedule (phase, stride 2^k) become plain linear ranges, and halving a
// region's stride splits its range in two consecutive parts.
#pragma once

#include <algorithm>
#include <bit>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "sortlast/image/image.hpp"

namespace sortlast {

class InterleavedLayout {
 public:
  InterleavedLayout() = default;

  // The layout of `pixels` pixels in `classes` classes; classes must be a power of two >= 1.
  InterleavedLayout(std::int64_t pixels, std::int64_t classes) : pixels_(pixels), classes_(classes) {
    if (classes < 1 || !std::has_single_bit(static_cast<std::uint64_t>(classes)))
      throw std::invalid_argument("interleaved layout: " + std::to_string(classes) + " classes is not a power of two");
    bits_ = std::countr_zero(static_cast<std::uint64_t>(classes));
    offset_.resize(static_cast<std::size_t>(classes) + 1);
    class_start_.resize(static_cast<std::size_t>(classes));
    for (std::int64_t t = 0; t < classes; ++t) {
      const std::int64_t c = reversed(t, bits_);
      const std::int64_t size = c < pixels ? (pixels - 1 - c) / classes + 1 : 0;
      class_start_[static_cast<std::size_t>(c)] = offset_[static_cast<std::size_t>(t)];
      offset_[static_cast<std::size_t>(t) + 1] = offset_[static_cast<std::size_t>(t)] + size;
    }
  }

  std::int64_t classes() const { return classes_; }
  std::int64_t pixels() const { return pixels_; }

  // The range [first, second) of the reordered buffer that holds the pixels whose index is
  // congruent to `phase` modulo `stride`. Throws std::invalid_argument unless stride is a power
  // of two dividing classes() and 0 <= phase < stride.
  std::pair<std::int64_t, std::int64_t> range(std::int64_t phase, std::int64_t stride) const {
    if (stride < 1 || !std::has_single_bit(static_cast<std::uint64_t>(stride)) || classes_ % stride != 0 || phase < 0 ||
        phase >= stride)
      throw std::invalid_argument("interleaved layout of " + std::to_string(classes_) + " classes holds no range for phase " +
                                  std::to_string(phase) + " stride " + std::to_string(stride));
    const int k = std::countr_zero(static_cast<std::uint64_t>(stride));
    const std::int64_t first = reversed(phase, k) << (bits_ - k);
    const std::int64_t last = first + (std::int64_t{1} << (bits_ - k));
    return {offset_[static_cast<std::size_t>(first)], offset_[static_cast<std::size_t>(last)]};
  }

  // Writes `image` (pixels() pixels) into `out` (pixels() x 1) in the reordered order. Groups of
  // classes() consecutive blank pixels are skipped: `out` must be blank where they go.
  template <class P>
  void reorder(const Image<P>& image, Image<P>& out) const {
    const P* src = image.data();
    P* dst = out.data();
    for (std::int64_t base = 0; base < pixels_; base += classes_) {
      const std::int64_t n = std::min(classes_, pixels_ - base);
      if (all_blank(src + base, n)) continue;
      const std::int64_t q = base >> bits_;
      for (std::int64_t c = 0; c < n; ++c) dst[class_start_[static_cast<std::size_t>(c)] + q] = src[base + c];
    }
  }

  // Makes `out` (pixels() positions) the reordered order of an image that holds image[i] at the
  // indices i in [first, last) and blank pixels elsewhere, for a frame after frame into the same
  // `out`: writes every position of [first, last) (blank ones too) and clears the other positions
  // within [clear_first, clear_last); `out` must be blank outside those two sets. Returns the
  // smallest range of positions holding [first, last) ({0, 0} when it is empty).
  template <class P>
  std::pair<std::int64_t, std::int64_t> reorder_range(const P* image, std::int64_t first, std::int64_t last,
                                                      std::int64_t clear_first, std::int64_t clear_last, P* out) const {
    std::int64_t held_first = pixels_, held_last = 0;
    for (std::int64_t t = 0; t < classes_; ++t) {
      const std::int64_t c = reversed(t, bits_);
      const std::int64_t begin = offset_[static_cast<std::size_t>(t)], end = offset_[static_cast<std::size_t>(t) + 1];
      const std::int64_t lo = begin + below(first, c), hi = begin + below(last, c);
      if (std::max(clear_first, begin) < std::min(clear_last, lo))
        std::fill(out + std::max(clear_first, begin), out + std::min(clear_last, lo), P{});
      if (std::max(clear_first, hi) < std::min(clear_last, end))
        std::fill(out + std::max(clear_first, hi), out + std::min(clear_last, end), P{});
      if (hi > lo) {
        held_first = std::min(held_first, lo);
        held_last = std::max(held_last, hi);
      }
    }
    const std::int64_t mask = classes_ - 1;
    const std::int64_t* start = class_start_.data();
    std::int64_t i = first;
    for (; i < last && (i & mask) != 0; ++i) out[start[i & mask] + (i >> bits_)] = image[i];
    for (; i + classes_ <= last; i += classes_) {  // sequential reads, one sequential write stream per class
      const std::int64_t q = i >> bits_;
      for (std::int64_t c = 0; c < classes_; ++c) out[start[c] + q] = image[i + c];
    }
    for (; i < last; ++i) out[start[i & mask] + (i >> bits_)] = image[i];
    if (held_last <= held_first) return {0, 0};
    return {held_first, held_last};
  }

  // Writes the pixels at positions [first, last) of the reordered `reordered` back to their
  // places in `image`; nothing else of `image` changes. A blank pixel is written only over a
  // non-blank one, so that blank pages of `image` stay untouched. Returns the smallest range
  // [lo, hi) of linear indices of `image` holding every non-blank pixel written ({0, 0}: none).
  template <class P>
  std::pair<std::int64_t, std::int64_t> restore(const Image<P>& reordered, std::int64_t first, std::int64_t last,
                                                Image<P>& image) const {
    const P* src = reordered.data();
    P* dst = image.data();
    std::int64_t written_first = pixels_, written_last = 0;
    for (std::int64_t t = 0; t < classes_; ++t) {
      const std::int64_t lo = std::max(first, offset_[static_cast<std::size_t>(t)]);
      const std::int64_t hi = std::min(last, offset_[static_cast<std::size_t>(t) + 1]);
      const std::int64_t c = reversed(t, bits_);
      for (std::int64_t j = lo; j < hi; ++j) {
        const std::int64_t index = ((j - offset_[static_cast<std::size_t>(t)]) << bits_) + c;
        P& to = dst[index];
        if (!is_blank(src[j])) {
          to = src[j];
          written_first = std::min(written_first, index);
          written_last = std::max(written_last, index + 1);
        } else if (!is_blank(to)) {
          to = src[j];
        }
      }
    }
    if (written_last <= written_first) return {0, 0};
    return {written_first, written_last};
  }

 private:
  // How many indices below n are congruent to c modulo classes().
  std::int64_t below(std::int64_t n, std::int64_t c) const { return n > c ? ((n - c - 1) >> bits_) + 1 : 0; }

  // The low `bits` bits of v in reverse order.
  static std::int64_t reversed(std::int64_t v, int bits) {
    std::int64_t r = 0;
    for (int b = 0; b < bits; ++b) r |= ((v >> b) & 1) << (bits - 1 - b);
    return r;
  }

  std::int64_t pixels_ = 0;
  std::int64_t classes_ = 1;
  int bits_ = 0;
  std::vector<std::int64_t> offset_{0, 0};       // offset_[t]: start of the t-th class in reordered order
  std::vector<std::int64_t> class_start_{0};     // class_start_[c]: start of residue class c
};

}  // namespace sortlast
