// A full-size image of one pixel format, stored row-major, and helpers on it.
#pragma once

#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <new>
#include <stdexcept>
#include <sys/mman.h>
#include <string>
#include <vector>

#include "sortlast/image/pixel.hpp"
#include "sortlast/image/rect.hpp"

namespace sortlast {

// The bytes of pixel storage (ZeroedAllocator) this process has allocated so far: what tests of
// "a later frame allocates no image" count, since that storage bypasses operator new.
inline std::atomic<std::int64_t>& pixel_bytes_allocated() {
  static std::atomic<std::int64_t> bytes{0};
  return bytes;
}

// Storage for pixels that starts out zero without writing it: large blocks are fresh anonymous
// pages, which the system zeroes on first touch (small ones come from calloc), and default
// construction writes nothing. A mostly blank subimage (or the thousands of them the simulator
// holds) thus occupies memory only where pixels were written. Valid for the pixel types, whose
// all-zero bytes are the blank pixel.
template <class T>
struct ZeroedAllocator {
  using value_type = T;
  static constexpr std::size_t kPagedBytes = std::size_t{1} << 20;
  ZeroedAllocator() = default;
  template <class U>
  ZeroedAllocator(const ZeroedAllocator<U>&) {}
  T* allocate(std::size_t n) {
    if (n > SIZE_MAX / sizeof(T)) throw std::bad_alloc();
    pixel_bytes_allocated().fetch_add(static_cast<std::int64_t>(n * sizeof(T)), std::memory_order_relaxed);
    void* p = nullptr;
    if (n * sizeof(T) >= kPagedBytes) {
      p = mmap(nullptr, n * sizeof(T), PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
      if (p == MAP_FAILED) throw std::bad_alloc();
    } else {
      p = std::calloc(n, sizeof(T));
      if (!p) throw std::bad_alloc();
    }
    return static_cast<T*>(p);
  }
  void deallocate(T* p, std::size_t n) {
    if (n * sizeof(T) >= kPagedBytes) munmap(p, n * sizeof(T));
    else std::free(p);
  }
  template <class U>
  void construct(U*) {}  // already zero
  template <class U, class... A>
  void construct(U* p, A&&... a) {
    ::new (static_cast<void*>(p)) U(std::forward<A>(a)...);
  }
  template <class U>
  friend bool operator==(const ZeroedAllocator&, const ZeroedAllocator<U>&) {
    return true;
  }
};

template <class P>
using PixelBuffer = std::vector<P, ZeroedAllocator<P>>;

template <class P>
class Image {
 public:
  using pixel_type = P;

  Image() = default;
  // A width x height image of blank pixels. Throws when a side is negative or the byte count
  // does not fit in memory addresses.
  Image(std::int64_t width, std::int64_t height) : width_(width), height_(height) {
    if (width < 0 || height < 0) throw std::invalid_argument("image size must not be negative");
    if (height != 0 && width > INT64_MAX / static_cast<std::int64_t>(sizeof(P)) / height)
      throw std::invalid_argument("image of " + std::to_string(width) + "x" + std::to_string(height) +
                                  " pixels is too large");
    pixels_.resize(static_cast<std::size_t>(width * height));
  }

  std::int64_t width() const { return width_; }
  std::int64_t height() const { return height_; }
  std::int64_t pixel_count() const { return width_ * height_; }
  Rect bounds() const { return {0, 0, width_, height_}; }

  P& at(std::int64_t x, std::int64_t y) { return pixels_[static_cast<std::size_t>(y * width_ + x)]; }
  const P& at(std::int64_t x, std::int64_t y) const {
    return pixels_[static_cast<std::size_t>(y * width_ + x)];
  }
  P* data() { return pixels_.data(); }
  const P* data() const { return pixels_.data(); }
  PixelBuffer<P>& pixels() { return pixels_; }
  const PixelBuffer<P>& pixels() const { return pixels_; }

 private:
  std::int64_t width_ = 0, height_ = 0;
  PixelBuffer<P> pixels_;
};

// Width x height row-major pixels that another owns (an Image, or a caller's buffer), read
// only: what an encoder reads. Valid while the owner's pixels are.
template <class P>
class ImageView {
 public:
  using pixel_type = P;
  ImageView() = default;
  ImageView(const P* pixels, std::int64_t width, std::int64_t height) : pixels_(pixels), width_(width), height_(height) {}
  ImageView(const Image<P>& image) : ImageView(image.data(), image.width(), image.height()) {}  // NOLINT: a view of it

  std::int64_t width() const { return width_; }
  std::int64_t height() const { return height_; }
  Rect bounds() const { return {0, 0, width_, height_}; }
  const P* data() const { return pixels_; }

 private:
  const P* pixels_ = nullptr;
  std::int64_t width_ = 0, height_ = 0;
};

// The smallest rectangle inside `area` holding every non-blank pixel of `image` (empty if none).
template <class P>
Rect bounding_rect(const ImageView<P>& image, const Rect& area) {
  const Rect a = intersect(area, image.bounds());
  std::int64_t x0 = a.x1, x1 = a.x0, y0 = a.y1, y1 = a.y0;
  for (std::int64_t y = a.y0; y < a.y1; ++y) {
    const P* row = image.data() + y * image.width() + a.x0;
    const std::int64_t first = first_nonblank(row, a.width());
    if (first == a.width()) continue;
    const std::int64_t end = end_of_nonblank(row, a.width());
    y0 = std::min(y0, y);
    y1 = y + 1;
    x0 = std::min(x0, a.x0 + first);
    x1 = std::max(x1, a.x0 + end);
  }
  const Rect r{x0, y0, x1, y1};
  return r.empty() ? Rect{} : r;
}

template <class P>
Rect bounding_rect(const Image<P>& image, const Rect& area) {
  return bounding_rect(ImageView<P>(image), area);
}

template <class P>
Rect bounding_rect(const Image<P>& image) {
  return bounding_rect(image, image.bounds());
}

// A copy of `image` that writes only the rows of `area` (which must hold every non-blank pixel):
// the rest of the copy stays untouched zero pages.
template <class P>
Image<P> sparse_copy(const Image<P>& image, const Rect& area) {
  Image<P> out(image.width(), image.height());
  const Rect a = intersect(area, image.bounds());
  for (std::int64_t y = a.y0; y < a.y1; ++y)
    std::copy(&image.at(a.x0, y), &image.at(a.x0, y) + a.width(), &out.at(a.x0, y));
  return out;
}

// The non-blank pixels of `image` inside `area`.
template <class P>
std::int64_t count_nonblank(const Image<P>& image, const Rect& area) {
  const Rect a = intersect(area, image.bounds());
  std::int64_t n = 0;
  for (std::int64_t y = a.y0; y < a.y1; ++y)
    for (std::int64_t x = a.x0; x < a.x1; ++x) n += !is_blank(image.at(x, y));
  return n;
}

template <class P>
std::int64_t count_nonblank(const Image<P>& image) {
  return count_nonblank(image, image.bounds());
}

}  // namespace sortlast
