// The gather as data movement: every rank's final piece travels from its own working image to
// its place in the root's image, the root decoding nothing. A piece travels as one contiguous
// message: received in place when its rows are whole (or it is one row), else its rows packed by
// the sender and copied into place by the root as soon as the piece has arrived, while the
// others still travel. A residue class of the image travels as one strided message. A piece can
// travel cropped to its sender's bounding rectangle (or to the whole rows that rectangle spans,
// which land in place), and a class of rows cropped to the rows from its first non-blank one to
// its last: a 32-byte header first, so that the root knows where the pixels go before they
// arrive.
//
// One contiguous message rather than a strided MPI type or a message per row: MPI moves a
// contiguous message with one copy, the receiver's, as soon as the sender has posted it, while
// a strided type or many messages move in fragments or handshakes that the two ranks take in
// turn, which an oversubscribed or busy machine serialises (docs/algorithms.md, "The gather").
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "sortlast/comm/communicator.hpp"
#include "sortlast/composite/statistics.hpp"
#include "sortlast/encode/wire.hpp"
#include "sortlast/image/image.hpp"
#include "sortlast/image/region.hpp"

namespace sortlast {

// Where the pixels of `region`, a residue class of the whole width x height image (stride > 1)
// of pixels or of rows, lie in a row-major image of P: the byte offset of the first and the
// layout (every stride-th pixel, or every stride-th row). Throws std::logic_error for a strided
// region of part of the image (no schedule makes one).
template <class P>
std::pair<std::size_t, StridedBytes> class_layout(const Region& region, std::int64_t width, std::int64_t height) {
  constexpr std::size_t px = sizeof(P);
  const auto s = static_cast<std::size_t>(region.stride);
  if (region.rows) {  // the class's rows of a band of whole rows (the whole image, or a crop of it)
    const Rect& r = region.rect;
    if (r.x0 != 0 || r.x1 != width || r.y0 < 0 || r.y1 > height)
      throw std::logic_error("a class of rows that is not one of whole rows of the image");
    const std::int64_t first = first_row_from(region, r.y0);
    const std::int64_t count = width > 0 ? pixel_count(region, width) / width : 0;
    const auto row = static_cast<std::size_t>(width) * px;
    return {static_cast<std::size_t>(first) * row, StridedBytes{row, s * row, static_cast<std::size_t>(count)}};
  }
  if (region.rect != Rect{0, 0, width, height})
    throw std::logic_error("a strided piece that is not a residue class of the whole image");
  const std::int64_t n = width * height;
  const std::int64_t count = region.phase < n ? (n - 1 - region.phase) / region.stride + 1 : 0;
  return {static_cast<std::size_t>(region.phase) * px, StridedBytes{px, s * px, static_cast<std::size_t>(count)}};
}

template <class P>
class PieceGatherer {
 public:
  static constexpr int kPieceTag = 900;   // a whole piece's pixels, or the header of a cropped one
  static constexpr int kPixelsTag = 902;  // the pixels of a cropped piece

  // Takes every rank's final piece (`pieces`, indexed by rank) of a width x height image (a
  // reordered row is height 1); `crop`: pieces of stride 1 travel cropped to the sender's
  // bounds. Allocates here only.
  void size_for(std::vector<Region> pieces, std::int64_t width, std::int64_t height, bool crop) {
    pieces_ = std::move(pieces);
    width_ = width;
    height_ = height;
    crop_ = crop;
    const std::size_t ranks = pieces_.size();
    handles_.assign(2 * ranks, Communicator::kNoRequest);
    headers_.assign(ranks, {});
    expected_.assign(ranks, 0);
    placed_.assign(ranks, Rect{});
    staging_at_.assign(ranks + 1, 0);
    std::size_t largest = 0;
    for (std::size_t r = 0; r < ranks; ++r) {
      // A piece of whole rows lands in place, but its cropped rectangle may not.
      const bool staged = pieces_[r].stride == 1 && (cropped(r) || !in_place(pieces_[r].rect));
      const std::size_t bytes = staged ? static_cast<std::size_t>(pieces_[r].rect.area()) * sizeof(P) : 0;
      staging_at_[r + 1] = staging_at_[r] + bytes;
      largest = std::max(largest, bytes);
    }
    // The root stages every piece that cannot land in place; a sender packs its own.
    if (staging_.size() < std::max(staging_at_.back(), largest)) staging_.resize(std::max(staging_at_.back(), largest));
  }
  // The requests the root has in flight at most.
  std::size_t most_in_flight() const { return handles_.size(); }

  // Brings every piece to `root`'s `image`, where this rank's own already is, calling
  // arrived(r) on the root as soon as all of rank r's piece is in place. Any other rank sends
  // its piece of `image`, every non-blank pixel of which lies inside `bounds`. On the root,
  // `dirty` (what of the image may be non-blank) grows by what arrives; pixels of a cropped
  // piece outside its rectangle are cleared inside the old `dirty` while the pieces travel.
  // Throws WireError on the root for a header that does not fit the piece, or a short piece.
  template <class Arrived>
  void gather(Communicator& comm, int root, Image<P>& image, const Rect& bounds, Rect& dirty, PixelPasses& passes,
              Arrived&& arrived) {
    if (comm.rank() != root) return send(comm, root, image, bounds, dirty, passes);
    const std::size_t ranks = pieces_.size();
    for (std::size_t r = 0; r < ranks; ++r) {
      if (static_cast<int>(r) == root) continue;
      if (cropped(r)) {
        handles_[r] = comm.post_receive(static_cast<int>(r), std::as_writable_bytes(std::span(headers_[r])), kPieceTag);
        continue;
      }
      post_piece_receive(comm, r, image, pieces_[r], kPieceTag, passes);
      dirty = unite(dirty, pieces_[r].rect);
    }
    const Rect stale = dirty;
    for (;;) {
      const Communicator::Completion c = comm.wait_any(handles_);
      if (c.index == Communicator::kNoneCompleted) break;
      const std::size_t r = c.index % ranks;
      if (c.index < ranks && cropped(r)) {  // a header
        const Region& piece = pieces_[r];
        const Rect crop = received_rect(r, c.bytes);
        if (piece.rows) clear_rows_around(image, piece, crop, stale, passes);
        else clear_around(image, piece.rect, crop, stale, passes);
        if (crop.empty()) {
          arrived(static_cast<int>(r));
          continue;
        }
        post_piece_receive(comm, r, image, cropped_to(piece, crop), kPixelsTag, passes);
        dirty = unite(dirty, crop);
        continue;
      }
      if (c.bytes != expected_[r])
        throw WireError("gather: piece from rank " + std::to_string(r) + " of " + std::to_string(c.bytes) +
                        " bytes, expected " + std::to_string(expected_[r]));
      if (!placed_[r].empty()) unstage(r, image, passes);
      arrived(static_cast<int>(r));
    }
  }

 private:
  // Pieces of stride 1 travel cropped when crop_ says so; classes of rows always do (a search of
  // their blank rows at the top and the bottom, which then do not travel).
  bool cropped(std::size_t r) const {
    const Region& piece = pieces_[r];
    if (piece.rect.empty()) return false;
    return piece.stride == 1 ? crop_ : piece.rows;
  }

  // What of `piece` travels when it is cropped to `crop`: the rectangle (stride 1), or the
  // piece's rows within the band `crop` (a class of rows).
  static Region cropped_to(const Region& piece, const Rect& crop) {
    return piece.rows ? Region{crop, piece.phase, piece.stride, true} : Region{crop, 0, 1};
  }

  // Whether a rectangle of the image is one run of memory: whole rows, or one row.
  bool in_place(const Rect& r) const { return r.empty() || (r.x0 == 0 && r.x1 == width_) || r.height() == 1; }

  std::size_t offset_of(const Rect& r) const { return static_cast<std::size_t>(r.y0 * width_ + r.x0) * sizeof(P); }

  // Posts the receive of rank r's `piece` (its pixels, or a cropped rectangle): in place when
  // it can be, else into r's staging slot, remembered in placed_[r] for unstage().
  void post_piece_receive(Communicator& comm, std::size_t r, Image<P>& image, const Region& piece, int tag,
                          PixelPasses& passes) {
    auto* base = reinterpret_cast<std::byte*>(image.data());
    const int from = static_cast<int>(r);
    const std::size_t slot = r + (tag == kPixelsTag ? pieces_.size() : 0);
    placed_[r] = Rect{};
    if (piece.stride > 1) {
      const auto [at, layout] = class_layout<P>(piece, width_, height_);
      expected_[r] = layout.bytes();
      handles_[slot] = comm.post_receive_strided(from, base + at, layout, tag);
    } else if (in_place(piece.rect)) {
      expected_[r] = static_cast<std::size_t>(piece.rect.area()) * sizeof(P);
      handles_[slot] = comm.post_receive(from, std::span(base + offset_of(piece.rect), expected_[r]), tag);
    } else {
      expected_[r] = static_cast<std::size_t>(piece.rect.area()) * sizeof(P);
      placed_[r] = piece.rect;
      handles_[slot] = comm.post_receive(from, std::span(staging_.data() + staging_at_[r], expected_[r]), tag);
    }
    passes.gather_moved += static_cast<std::int64_t>(expected_[r] / sizeof(P));
  }

  // Copies rank r's staged rows to their place.
  void unstage(std::size_t r, Image<P>& image, PixelPasses& passes) {
    const Rect& rect = placed_[r];
    const auto* from = reinterpret_cast<const P*>(staging_.data() + staging_at_[r]);
    for (std::int64_t y = rect.y0; y < rect.y1; ++y, from += rect.width())
      std::copy(from, from + rect.width(), image.data() + y * width_ + rect.x0);
    passes.gather_copied += rect.area();
  }

  // The whole rows of `piece` that `crop` spans, in place of `crop`, when the piece is whole
  // rows, nothing else in those rows may be non-blank (`dirty` holds all that may be), and the
  // rows are at most kRowsOverCrop times the crop's pixels: whole rows land in place on the root,
  // without the sender's packing and the root's copy into place (each a pass over the crop, on
  // the way of the piece), which outweighs carrying the blank pixels beside the crop.
  static constexpr std::int64_t kRowsOverCrop = 2;
  Rect whole_rows_if_cheaper(const Rect& crop, const Rect& piece, const Rect& dirty) const {
    if (crop.empty() || in_place(crop) || piece.x0 != 0 || piece.x1 != width_) return crop;
    const Rect rows{0, crop.y0, width_, crop.y1};
    const Rect maybe = intersect(dirty, rows);
    if (!maybe.empty() && (maybe.x0 < crop.x0 || maybe.x1 > crop.x1)) return crop;
    return rows.area() <= kRowsOverCrop * crop.area() ? rows : crop;
  }

  void send(Communicator& comm, int root, const Image<P>& image, const Rect& bounds, const Rect& dirty,
            PixelPasses& passes) {
    const auto me = static_cast<std::size_t>(comm.rank());
    const auto* base = reinterpret_cast<const std::byte*>(image.data());
    std::size_t posted = 0;
    int tag = kPieceTag;
    Region piece = pieces_[me];
    if (cropped(me)) {
      const Rect crop = piece.rows ? nonblank_rows(image, piece, bounds, passes)
                                   : whole_rows_if_cheaper(intersect(bounds, piece.rect), piece.rect, dirty);
      headers_[me] = crop.empty() ? std::array<std::int64_t, 4>{} : std::array{crop.x0, crop.y0, crop.x1, crop.y1};
      handles_[posted++] = comm.post_send(root, std::as_bytes(std::span(headers_[me])), kPieceTag);
      if (crop.empty()) return comm.wait_all(std::span(handles_.data(), posted));
      piece = cropped_to(piece, crop);
      tag = kPixelsTag;
    }
    const Rect& r = piece.rect;
    const auto bytes = static_cast<std::size_t>(r.area()) * sizeof(P);
    if (piece.stride > 1) {
      const auto [at, layout] = class_layout<P>(piece, width_, height_);
      handles_[posted++] = comm.post_send_strided(root, base + at, layout, tag);
      passes.gather_moved += static_cast<std::int64_t>(layout.bytes() / sizeof(P));
    } else if (in_place(r)) {
      handles_[posted++] = comm.post_send(root, std::span(base + (r.empty() ? 0 : offset_of(r)), bytes), tag);
      passes.gather_moved += r.area();
    } else {
      auto* packed = reinterpret_cast<P*>(staging_.data());
      for (std::int64_t y = r.y0; y < r.y1; ++y, packed += r.width())
        std::copy(image.data() + y * width_ + r.x0, image.data() + y * width_ + r.x1, packed);
      passes.gather_copied += r.area();
      handles_[posted++] = comm.post_send(root, std::span(staging_.data(), bytes), tag);
      passes.gather_moved += r.area();
    }
    comm.wait_all(std::span(handles_.data(), posted));
  }

  // The rectangle in rank r's header (`bytes` long), checked against its piece: all zeros for
  // none, else a non-empty part of the piece.
  Rect received_rect(std::size_t r, std::size_t bytes) const {
    const auto& h = headers_[r];
    const Rect crop{h[0], h[1], h[2], h[3]};
    if (bytes == sizeof(h) && crop == Rect{}) return crop;
    const bool rows_ok = !pieces_[r].rows || (crop.x0 == 0 && crop.x1 == width_);
    if (bytes != sizeof(h) || crop.x0 >= crop.x1 || crop.y0 >= crop.y1 || !pieces_[r].rect.contains(crop) || !rows_ok)
      throw WireError("gather: piece from rank " + std::to_string(r) + ": a header of " + std::to_string(bytes) +
                      " bytes whose rectangle is not a non-empty part of the piece");
    return crop;
  }

  // The whole rows from the first row of `piece` (a class of rows) holding a non-blank pixel to
  // the last, within `bounds` (empty when there is none). Reads the blank rows above and below.
  Rect nonblank_rows(const Image<P>& image, const Region& piece, const Rect& bounds, PixelPasses& passes) const {
    const Rect band = intersect(piece.rect, Rect{0, bounds.y0, width_, bounds.y1});
    if (band.empty() || bounds.empty()) return Rect{};
    const std::int64_t s = piece.stride;
    const std::int64_t top = first_row_from(piece, band.y0);
    const auto blank_row = [&](std::int64_t y) {
      passes.bounds_scanned += bounds.width();
      return all_blank(image.data() + y * width_ + bounds.x0, bounds.width());
    };
    std::int64_t y0 = top;
    while (y0 < band.y1 && blank_row(y0)) y0 += s;
    if (y0 >= band.y1) return Rect{};
    std::int64_t y1 = top + (band.y1 - 1 - top) / s * s;  // the class's last row in the band
    while (y1 > y0 && blank_row(y1)) y1 -= s;
    return Rect{0, y0, width_, y1 + 1};
  }

  // Sets blank the rows of `piece` (a class of rows) outside the band `hole` (whole rows, or
  // empty) that may be non-blank (inside `stale`).
  static void clear_rows_around(Image<P>& image, const Region& piece, const Rect& hole, const Rect& stale,
                                PixelPasses& passes) {
    const Rect area = intersect(piece.rect, stale);
    const std::int64_t w = image.width();
    if (area.empty()) return;
    for (std::int64_t y = first_row_from(piece, area.y0); y < area.y1; y += piece.stride) {
      if (!hole.empty() && y >= hole.y0 && y < hole.y1) continue;
      std::fill(image.data() + y * w + area.x0, image.data() + y * w + area.x1, P{});
      passes.cleared += area.width();
    }
  }

  // Sets blank the pixels of `piece` outside `hole` that may be non-blank (inside `stale`).
  static void clear_around(Image<P>& image, const Rect& piece, const Rect& hole, const Rect& stale, PixelPasses& passes) {
    const Rect area = intersect(piece, stale);
    const std::int64_t w = image.width();
    for_each_row_outside(area, hole, [&](std::int64_t y, std::int64_t x0, std::int64_t x1) {
      if (x1 <= x0) return;
      std::fill(image.data() + y * w + x0, image.data() + y * w + x1, P{});
      passes.cleared += x1 - x0;
    });
  }

  std::vector<Region> pieces_;
  std::int64_t width_ = 0, height_ = 0;
  bool crop_ = false;
  // On the root: [0, ranks) rank r's piece or header, [ranks, 2 ranks) the pixels of its cropped
  // piece. On any other rank: its own sends.
  std::vector<Communicator::RequestHandle> handles_;
  std::vector<std::array<std::int64_t, 4>> headers_;  // rank r's header (the root), or this rank's
  std::vector<std::size_t> expected_;                 // the bytes rank r's piece must have
  std::vector<Rect> placed_;                          // where rank r's staged rows go (empty: in place)
  // Receive storage that is not written when it grows: the pages are touched first by MPI.
  std::vector<std::byte, ZeroedAllocator<std::byte>> staging_;
  std::vector<std::size_t> staging_at_;  // rank r's slot at [staging_at_[r], staging_at_[r + 1])
};

}  // namespace sortlast
