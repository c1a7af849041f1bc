// The order in which a rank's rounds run over its pixels, owned by RankCompositor. Identity: the
// rounds run on the image itself, in image order. Interleaved (the interleaved schedule with an
// encoding that sends no rectangle, runs_reordered): the rounds run on the layout's own row,
// the subimage reordered once by InterleavedLayout, so that every region of the plan is one
// range of that row. The layout maps a frame's subimage in (identity: nothing; interleaved: the
// reorder of the rows of its bounding rectangle, clearing what the last frame left), says where
// a piece of the image lies in the buffer the rounds run on (for the gather), and maps pieces out
// in image order (identity: they are there; interleaved: InterleavedLayout::restore).
#pragma once

#include <algorithm>
#include <cstdint>
#include <memory>
#include <stdexcept>

#include "sortlast/composite/statistics.hpp"
#include "sortlast/base/clock.hpp"
#include "sortlast/encode/encoding_kind.hpp"
#include "sortlast/encode/wire.hpp"
#include "sortlast/image/image.hpp"
#include "sortlast/image/interleaved_layout.hpp"
#include "sortlast/image/region.hpp"
#include "sortlast/schedule/schedule.hpp"

namespace sortlast {

// Whether `plan` with `encoding` runs on the subimage reordered once by InterleavedLayout with
// plan.interleave_classes classes: the interleaved schedule with an encoding that sends no
// rectangle (full, rle). The rectangle encodings keep the image's own order and the strided
// walk: the bounding rectangle of a range of the reordered row covers nearly all of it.
inline bool runs_reordered(const Plan& plan, EncodingKind encoding) {
  return plan.interleave_classes > 1 && !uses_rect(encoding);
}

// `region` (a class of the width x height image, or empty) as the range of `layout`'s reordered
// row (layout.pixels() x 1) that holds the same pixels. Throws std::logic_error for a region that
// is not a class of the whole image, std::invalid_argument (from the layout) for a stride that
// does not divide layout.classes().
inline Region reordered_region(const Region& region, const InterleavedLayout& layout, std::int64_t width,
                               std::int64_t height) {
  if (is_empty(region)) return region;
  if (region.rect != Rect{0, 0, width, height})
    throw std::logic_error("an interleaved plan holds a region that is not a class of the whole image");
  const auto [first, last] = layout.range(region.phase, region.stride);
  return last > first ? Region{{first, 0, last, 1}, 0, 1} : Region{};
}

// `plan` with every region turned into its range of the reordered row, as reordered_region does.
inline Plan reordered_plan(const Plan& plan, const InterleavedLayout& layout, std::int64_t width, std::int64_t height) {
  const auto to_range = [&](Region& region) { region = reordered_region(region, layout, width, height); };
  Plan out = plan;
  for (Round& r : out.rounds) {
    for (Transfer& t : r.sends) to_range(t.region);
    for (Transfer& t : r.receives) to_range(t.region);
    to_range(r.keep);
  }
  to_range(out.result);
  return out;
}

// Makes `image` equal to `pixels` (whose non-blank pixels lie in `bounds`) writing only the
// rows of `bounds` and the pixels of `dirty` (the only ones that may be non-blank now).
template <class P>
void load_sparse(Image<P>& image, const P* pixels, const Rect& bounds, const Rect& dirty) {
  const std::int64_t w = image.width();
  P* out = image.data();
  const Rect rows = unite(bounds, dirty);
  for (std::int64_t y = rows.y0; y < rows.y1; ++y) {
    P* row = out + y * w;
    const bool in_bounds = y >= bounds.y0 && y < bounds.y1;
    const bool in_dirty = y >= dirty.y0 && y < dirty.y1;
    if (in_bounds) std::copy(pixels + y * w + bounds.x0, pixels + y * w + bounds.x1, row + bounds.x0);
    if (!in_dirty) continue;
    if (!in_bounds) {
      std::fill(row + dirty.x0, row + dirty.x1, P{});
      continue;
    }
    if (dirty.x0 < bounds.x0) std::fill(row + dirty.x0, row + std::min(dirty.x1, bounds.x0), P{});
    if (dirty.x1 > bounds.x1) std::fill(row + std::max(dirty.x0, bounds.x1), row + dirty.x1, P{});
  }
}

template <class P>
class Layout {
 public:
  // How a frame starts once map_in() has put its subimage in the order the rounds run in.
  struct Start {
    const P* source = nullptr;  // the rounds read the subimage here, left where it is (null: in the buffer)
    Rect bounds;                // of the buffer: holds every non-blank pixel of the subimage
    double bounds_seconds = 0;  // the time finding `bounds` took, and reordering (interleaved)
    Rect found;                 // of the image: holds every non-blank pixel of the subimage
  };

  // The layout for `plan` (regions of the width x height image) with `encoding`: interleaved
  // when runs_reordered(plan, encoding), else identity. An interleaved layout with the classes
  // and size it had keeps its row and what the row holds; the class table is taken from
  // `share` (may be null) when that has the same one (the simulator's virtual ranks share one).
  // Returns true when the buffer is a new row (blank). Allocates only when the plan or the
  // classes change.
  bool choose(const Plan& plan, EncodingKind encoding, std::int64_t width, std::int64_t height,
              const Layout* share = nullptr) {
    width_ = width;
    height_ = height;
    interleaved_ = runs_reordered(plan, encoding);
    if (!interleaved_) return false;
    const std::int64_t n = width * height;
    const auto fits = [&](const std::shared_ptr<const InterleavedLayout>& t) {
      return t && t->pixels() == n && t->classes() == plan.interleave_classes;
    };
    bool fresh = false;
    if (!fits(classes_)) {
      classes_ = share && fits(share->classes_) ? share->classes_
                                                : std::make_shared<const InterleavedLayout>(n, plan.interleave_classes);
      row_ = Image<P>(n, 1);
      fresh = true;
    }
    row_plan_ = reordered_plan(plan, *classes_, width, height);
    return fresh;
  }

  bool interleaved() const { return interleaved_; }

  // `plan` (the one choose() was given) as the rounds run it: its regions as they lie in buffer().
  const Plan& rounds_plan(const Plan& plan) const { return interleaved_ ? row_plan_ : plan; }

  // What the rounds run on: `image` itself (identity) or the row (interleaved).
  Image<P>& buffer(Image<P>& image) { return interleaved_ ? row_ : image; }
  const Image<P>& buffer(const Image<P>& image) const { return interleaved_ ? row_ : image; }
  std::int64_t buffer_width() const { return interleaved_ ? width_ * height_ : width_; }
  std::int64_t buffer_height() const { return interleaved_ ? 1 : height_; }

  // Where `piece` (a region of the image) lies in the buffer.
  Region in_buffer(const Region& piece) const {
    return interleaved_ ? reordered_region(piece, *classes_, width_, height_) : piece;
  }

  // Maps a frame's subimage in: `source` (width x height, image order), or `image` itself when
  // source is null, with every non-blank pixel inside `bounds`, found in `bounds_seconds`.
  // Identity: the subimage stays where it is, except that depth pixels from a source are copied
  // into `image` (the rows of their bounding rectangle; `image_stale` holds what it may hold
  // from before), their blank ones brought to their one all-zero form. Interleaved: the rows of
  // the subimage's bounding rectangle (searched for within `bounds`) are reordered into the
  // row, whose pixels inside `row_stale` (what the last frame left) are cleared elsewhere; depth
  // pixels from a source are then brought to their all-zero form in the whole row. Counts its
  // passes into `passes`.
  Start map_in(Image<P>& image, const P* source, const Rect& bounds, double bounds_seconds, const Rect& image_stale,
               const Rect& row_stale, PixelPasses& passes) {
    const std::int64_t n = width_ * height_;
    const P* from = source ? source : image.data();
    if (interleaved_) {
      Stopwatch clock;  // the search and the reorder are the first round's encoding work
      const Rect found = bounding_rect(ImageView<P>(from, width_, height_), bounds);
      passes.bounds_scanned += bounds.area();
      const auto [lo, hi] =
          classes_->reorder_range(from, found.y0 * width_, found.y1 * width_, row_stale.x0, row_stale.x1, row_.data());
      passes.copied_in += found.height() * width_;
      if constexpr (operator_of<P> == Operator::depth) {
        if (source) {
          clear_blank_pixels(row_.data(), row_.pixel_count());
          passes.cleared += n;
        }
      }
      return Start{nullptr, hi > lo ? Rect{lo, 0, hi, 1} : Rect{}, bounds_seconds + clock.lap(), found};
    }
    if constexpr (operator_of<P> == Operator::depth) {
      if (source) {
        Stopwatch clock;
        const Rect found = bounding_rect(ImageView<P>(source, width_, height_), Rect{0, 0, width_, height_});
        const double seconds = clock.lap();
        load_sparse(image, source, found, image_stale);
        for (std::int64_t y = found.y0; y < found.y1; ++y) clear_blank_pixels(&image.at(found.x0, y), found.width());
        passes.bounds_scanned += n;
        passes.copied_in += unite(found, image_stale).height() * width_;
        return Start{nullptr, found, seconds, found};
      }
    }
    return Start{source, bounds, bounds_seconds, bounds};
  }

  // Maps `piece` (a region of the image) out of the buffer of `image` into `into`, an image of
  // the image's size, in image order. Identity: copies its pixels (nothing when `into` is
  // `image`). Interleaved: puts the row's pixels back (InterleavedLayout::restore: a blank pixel
  // is written only over a non-blank one), counted as reordered in `passes`. Returns the rows of
  // `into` it may have made non-blank.
  Rect map_out(const Region& piece, const Image<P>& image, Image<P>& into, PixelPasses& passes) const {
    if (is_empty(piece)) return Rect{};
    if (!interleaved_) {
      if (&into == &image) return Rect{};
      for_each_span(piece, piece.rect, width_, [&](const Span& s) { copy_span(into.data(), image.data(), s); });
      return piece.rect;
    }
    const Region range = in_buffer(piece);
    if (is_empty(range)) return Rect{};
    const auto [lo, hi] = classes_->restore(row_, range.rect.x0, range.rect.x1, into);
    passes.reordered += range.rect.width();
    return hi > lo ? Rect{0, lo / width_, width_, (hi - 1) / width_ + 1} : Rect{};
  }

 private:
  bool interleaved_ = false;
  std::int64_t width_ = 0, height_ = 0;
  // Interleaved: the class table, the row the rounds run on, and the plan as ranges of the row.
  std::shared_ptr<const InterleavedLayout> classes_;
  Image<P> row_;
  Plan row_plan_;
};

}  // namespace sortlast
