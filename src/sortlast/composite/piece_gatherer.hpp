// The gather as data movement: every rank's final piece, already in image order in its own
// working image, lands straight in the root's image at its place (a strided message: the rows
// of a rectangle, or every stride-th pixel). The root decodes nothing. A piece can travel
// cropped to its sender's bounding rectangle: a 32-byte header first, so that the root knows
// where the pixels go before they arrive.
#pragma once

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

// Where the pixels of `region`, a rectangle (stride 1) or a residue class of the whole
// width x height image, lie in a row-major image of P: the offset of the first and the layout.
// Throws std::logic_error for a strided region of part of the image (no schedule makes one).
template <class P>
std::pair<std::size_t, StridedBytes> strided_layout(const Region& region, std::int64_t width, std::int64_t height) {
  constexpr std::size_t px = sizeof(P);
  const Rect& r = region.rect;
  if (r.empty()) return {0, StridedBytes{px, px, 0}};
  if (region.stride == 1) {
    const auto first = static_cast<std::size_t>(r.y0 * width + r.x0) * px;
    if (r.x0 == 0 && r.x1 == width) return {first, StridedBytes{static_cast<std::size_t>(r.area()) * px, 0, 1}};
    return {first, StridedBytes{static_cast<std::size_t>(r.width()) * px, static_cast<std::size_t>(width) * px,
                                static_cast<std::size_t>(r.height())}};
  }
  if (r != Rect{0, 0, width, height})
    throw std::logic_error("a strided piece that is not a residue class of the whole image");
  const std::int64_t n = width * height;
  const std::int64_t count = region.phase < n ? (n - 1 - region.phase) / region.stride + 1 : 0;
  return {static_cast<std::size_t>(region.phase) * px,
          StridedBytes{px, static_cast<std::size_t>(region.stride) * px, static_cast<std::size_t>(count)}};
}

template <class P>
class PieceGatherer {
 public:
  static constexpr int kPieceTag = 900;   // a whole piece, or the header of a cropped one
  static constexpr int kPixelsTag = 902;  // the pixels of a cropped piece

  // Takes every rank's final piece (`pieces`, indexed by rank, in image order) of a
  // width x height image; `crop`: pieces of stride 1 travel cropped to the sender's bounds.
  // Allocates here only.
  void size_for(std::vector<Region> pieces, std::int64_t width, std::int64_t height, bool crop) {
    pieces_ = std::move(pieces);
    width_ = width;
    height_ = height;
    crop_ = crop;
    const std::size_t ranks = pieces_.size();
    handles_.assign(2 * ranks, Communicator::kNoRequest);
    headers_.assign(ranks, {});
    expected_.assign(ranks, 0);
  }
  // The requests the root has in flight at most.
  std::size_t most_in_flight() const { return handles_.size(); }

  // Brings every piece to `root`'s `image`, where this rank's own already is. Any other rank
  // sends its piece of `image`, every non-blank pixel of which lies inside `bounds`. On the root,
  // `dirty` (what of the image may be non-blank) grows by what arrives; pixels of a cropped
  // piece outside its rectangle are cleared inside the old `dirty` while the pieces travel.
  // Throws WireError on the root for a header that does not fit the piece, or a short piece.
  void gather(Communicator& comm, int root, Image<P>& image, const Rect& bounds, Rect& dirty, PixelPasses& passes) {
    const int me = comm.rank();
    if (me != root) return send(comm, root, image, bounds, passes);
    auto* base = reinterpret_cast<std::byte*>(image.data());
    const std::size_t ranks = pieces_.size();
    for (std::size_t r = 0; r < ranks; ++r) {
      if (static_cast<int>(r) == root) continue;
      if (cropped(r)) {
        handles_[r] = comm.post_receive(static_cast<int>(r), std::as_writable_bytes(std::span(headers_[r])), kPieceTag);
        continue;
      }
      const auto [at, layout] = strided_layout<P>(pieces_[r], width_, height_);
      expected_[r] = layout.bytes();
      handles_[r] = comm.post_receive_strided(static_cast<int>(r), base + at, layout, kPieceTag);
      dirty = unite(dirty, pieces_[r].rect);
      passes.gather_moved += static_cast<std::int64_t>(layout.bytes() / sizeof(P));
    }
    const Rect stale = dirty;
    for (;;) {
      const Communicator::Completion c = comm.wait_any(handles_);
      if (c.index == Communicator::kNoneCompleted) break;
      const std::size_t r = c.index % ranks;
      if (c.index >= ranks || !cropped(r)) {
        if (c.bytes != expected_[r])
          throw WireError("gather: piece from rank " + std::to_string(r) + " of " + std::to_string(c.bytes) +
                          " bytes, expected " + std::to_string(expected_[r]));
        continue;
      }
      const Rect crop = received_rect(r, c.bytes);
      if (!crop.empty()) {
        const auto [at, layout] = strided_layout<P>(Region{crop, 0, 1}, width_, height_);
        expected_[r] = layout.bytes();
        handles_[ranks + r] = comm.post_receive_strided(static_cast<int>(r), base + at, layout, kPixelsTag);
        dirty = unite(dirty, crop);
        passes.gather_moved += crop.area();
      }
      clear_around(image, pieces_[r].rect, crop, stale, passes);
    }
  }

 private:
  bool cropped(std::size_t r) const { return crop_ && pieces_[r].stride == 1 && !pieces_[r].rect.empty(); }

  void send(Communicator& comm, int root, const Image<P>& image, const Rect& bounds, PixelPasses& passes) {
    const auto me = static_cast<std::size_t>(comm.rank());
    const Region& piece = pieces_[me];
    const auto* base = reinterpret_cast<const std::byte*>(image.data());
    std::size_t posted = 0;
    if (cropped(me)) {
      const Rect crop = intersect(bounds, piece.rect);
      headers_[me] = crop.empty() ? std::array<std::int64_t, 4>{} : std::array{crop.x0, crop.y0, crop.x1, crop.y1};
      handles_[posted++] = comm.post_send(root, std::as_bytes(std::span(headers_[me])), kPieceTag);
      if (!crop.empty()) {
        const auto [at, layout] = strided_layout<P>(Region{crop, 0, 1}, width_, height_);
        handles_[posted++] = comm.post_send_strided(root, base + at, layout, kPixelsTag);
        passes.gather_moved += crop.area();
      }
    } else {
      const auto [at, layout] = strided_layout<P>(piece, width_, height_);
      handles_[posted++] = comm.post_send_strided(root, base + at, layout, kPieceTag);
      passes.gather_moved += static_cast<std::int64_t>(layout.bytes() / sizeof(P));
    }
    comm.wait_all(std::span(handles_.data(), posted));
  }

  // The rectangle in rank r's header (`bytes` long), checked against its piece: all zeros for
  // none, else a non-empty part of the piece.
  Rect received_rect(std::size_t r, std::size_t bytes) const {
    const auto& h = headers_[r];
    const Rect crop{h[0], h[1], h[2], h[3]};
    if (bytes == sizeof(h) && crop == Rect{}) return crop;
    if (bytes != sizeof(h) || crop.x0 >= crop.x1 || crop.y0 >= crop.y1 || !pieces_[r].rect.contains(crop))
      throw WireError("gather: piece from rank " + std::to_string(r) + ": a header of " + std::to_string(bytes) +
                      " bytes whose rectangle is not a non-empty part of the piece");
    return crop;
  }

  // Sets blank the pixels of `piece` outside `hole` that may be non-blank (inside `stale`).
  static void clear_around(Image<P>& image, const Rect& piece, const Rect& hole, const Rect& stale, PixelPasses& passes) {
    const Rect area = intersect(piece, stale);
    const std::int64_t w = image.width();
    const auto clear = [&](std::int64_t y, std::int64_t x0, std::int64_t x1) {
      if (x1 <= x0) return;
      std::fill(image.data() + y * w + x0, image.data() + y * w + x1, P{});
      passes.cleared += x1 - x0;
    };
    for (std::int64_t y = area.y0; y < area.y1; ++y) {
      if (hole.empty() || y < hole.y0 || y >= hole.y1) {
        clear(y, area.x0, area.x1);
        continue;
      }
      clear(y, area.x0, std::min(area.x1, hole.x0));
      clear(y, std::max(area.x0, hole.x1), area.x1);
    }
  }

  std::vector<Region> pieces_;
  std::int64_t width_ = 0, height_ = 0;
  bool crop_ = false;
  // On the root: [0, ranks) rank r's piece or header, [ranks, 2 ranks) the pixels of its cropped
  // piece. On any other rank: its own sends.
  std::vector<Communicator::RequestHandle> handles_;
  std::vector<std::array<std::int64_t, 4>> headers_;  // rank r's header (the root), or this rank's
  std::vector<std::size_t> expected_;                 // the bytes rank r's pieces must have
};

}  // namespace sortlast
