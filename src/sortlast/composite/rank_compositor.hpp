// One rank's part of compositing, round by round, without any communication: encode what a
// round sends, then combine what it receives. The MPI driver moves the messages between these
// steps over a Communicator; the simulator moves them in memory for thousands of virtual ranks.
// Both therefore do exactly the same pixel work in the same order.
#pragma once

#include <algorithm>
#include <stdexcept>
#include <vector>

#include "sortlast/composite/statistics.hpp"
#include "sortlast/composite/stopwatch.hpp"
#include "sortlast/encode/encoding.hpp"
#include "sortlast/image/interleaved_layout.hpp"
#include "sortlast/schedule/schedule.hpp"

namespace sortlast {

// P is the compositing pixel, W the pixel on the wire. The object works on an image and a plan
// that its owner keeps (the driver's working image across frames, or a virtual rank's
// subimage), and may be reused for any number of frames: start_frame() or start_frame_from()
// begins each.
template <class P, class W>
class RankCompositor {
 public:
  // Works on `image` with `plan`; both must outlive this object (the image may be reassigned
  // between frames, to one of the same size).
  RankCompositor(Image<P>& image, const Plan& plan, EncodingKind encoding, int rank)
      : image_(&image), plan_(&plan), encoding_(encoding), bounds_(image.bounds()) {
    stats_.rank = rank;
    stats_.stages.resize(plan.rounds.size());
  }

  // Starts a frame: the image holds this rank's subimage, with every non-blank pixel inside
  // `bounds`; finding them took `bounds_seconds` (counted as encoding of the first round, and
  // only for the encodings that send rectangles). Resets the statistics.
  void start_frame(const Rect& bounds, double bounds_seconds) {
    for (StageStats& s : stats_.stages) s = StageStats{};
    stats_.t_gather = 0;
    stats_.t_frame = 0;
    passes_ = PixelPasses{};
    source_ = nullptr;
    bounds_ = uses_rect(encoding_) ? intersect(bounds, image_->bounds()) : image_->bounds();
    dirty_ = intersect(bounds, image_->bounds());
    if (uses_rect(encoding_) && !stats_.stages.empty()) stats_.stages[0].t_encode += bounds_seconds;
  }

  // As start_frame(bounds, seconds), finding the bounding rectangle itself when the encoding
  // needs one (and otherwise taking the whole image).
  void start_frame() {
    if (!uses_rect(encoding_)) return start_frame(image_->bounds(), 0);
    Stopwatch clock;
    const Rect bounds = bounding_rect(*image_);
    start_frame(bounds, clock.lap());
  }

  // Starts a frame whose subimage is `source` (the image's size, row-major, every non-blank
  // pixel inside `bounds`), left where it is: the sends are encoded from it, and the first
  // received message is combined with it straight into the image, whose pixels inside `stale`
  // (an earlier frame's) are overwritten or cleared where this rank owns them. `source` must
  // stay unchanged until finish_frame().
  void start_frame_from(const P* source, const Rect& bounds, double bounds_seconds, const Rect& stale) {
    start_frame(bounds, bounds_seconds);
    source_ = source;
    stale_ = stale;
    dirty_ = unite(stale, dirty_);
  }

  // Ends the rounds of a frame: this rank's part of the final image (result()) is then in the
  // image, even when no message ever reached it.
  void finish_frame() {
    if (source_ && !is_empty(plan_->result)) copy_from_source(plan_->result, Rect{});
    source_ = nullptr;
  }

  std::size_t rounds() const { return plan_->rounds.size(); }
  const Round& round(std::size_t k) const { return plan_->rounds[k]; }

  // Begins round k: its sends are encoded from the pixels this rank owns now, whatever it
  // receives in the round meanwhile. Call before encode_send() and composite_receive() of k.
  void begin_round(std::size_t k) {
    const Round& r = plan_->rounds[k];
    send_bounds_ = bounds_;
    bounds_ = intersect(bounds_, r.keep.rect);
    sending_from_ = source_ ? ImageView<P>(source_, image_->width(), image_->height()) : ImageView<P>(*image_);
    stats_.stages[k].messages_sent = static_cast<std::int64_t>(r.sends.size());
    stats_.stages[k].messages_received = static_cast<std::int64_t>(r.receives.size());
  }

  // Replaces `message` by the message of send i of round k.
  void encode_send(std::size_t k, std::size_t i, Bytes& message) {
    StageStats& stage = stats_.stages[k];
    Stopwatch clock;
    message.clear();
    const Region& region = plan_->rounds[k].sends[i].region;
    encode<W>(encoding_, sending_from_, region, send_bounds_, message);
    passes_.encoded += pixel_count(region, send_bounds_, image_->width());
    stage.bytes_sent += static_cast<std::int64_t>(message.size());
    stage.t_encode += clock.lap();
  }

  // Combines `message`, receive i of round k, into the image. The receives of a round must be
  // combined in plan order. Throws WireError naming the round and the sender for a malformed
  // message.
  void composite_receive(std::size_t k, std::size_t i, std::span<const std::byte> message) {
    const Transfer& t = plan_->rounds[k].receives[i];
    const Region& keep = plan_->rounds[k].keep;
    StageStats& stage = stats_.stages[k];
    Stopwatch clock;
    const Combine mode = t.peer_in_front ? Combine::incoming_in_front : Combine::incoming_behind;
    // The first message of a frame started from a source: combined with the source's pixels
    // when it covers all this rank keeps, else after they are copied in.
    const P* base = nullptr;
    if (source_ && t.region == keep) {
      base = source_;
    } else if (source_) {
      copy_from_source(keep, Rect{});
      source_ = nullptr;
    }
    Decoded d;
    try {
      d = decode<W>(encoding_, message, *image_, t.region, mode, base);
    } catch (const WireError& e) {
      throw WireError("round " + std::to_string(k + 1) + ": message from rank " + std::to_string(t.peer) + ": " +
                      e.what());
    }
    if (base) {
      passes_.combined += pixel_count(t.region, d.bounds, image_->width());
      copy_from_source(keep, d.bounds);  // what the message did not reach
      source_ = nullptr;
    } else {
      passes_.combined += d.pixels;
    }
    bounds_ = unite(bounds_, d.bounds);
    dirty_ = unite(dirty_, d.bounds);
    stage.pixels_composited += d.pixels;
    stage.bytes_received += static_cast<std::int64_t>(message.size());
    stage.t_composite += clock.lap();
  }

  // Round k at once, for callers that hold all its messages: the sends' messages into
  // `messages` (one per send, in plan order), or the receives' messages combined.
  void encode_round(std::size_t k, std::vector<Bytes>& messages) {
    begin_round(k);
    messages.resize(plan_->rounds[k].sends.size());
    for (std::size_t i = 0; i < messages.size(); ++i) encode_send(k, i, messages[i]);
  }
  void composite_round(std::size_t k, std::span<const Bytes> messages) {
    for (std::size_t i = 0; i < plan_->rounds[k].receives.size(); ++i) composite_receive(k, i, messages[i]);
  }

  void add_comm_time(std::size_t k, double seconds) { stats_.stages[k].t_comm += seconds; }

  Image<P>& image() { return *image_; }
  const Region& result() const { return plan_->result; }
  RankStats& stats() { return stats_; }
  PixelPasses& passes() { return passes_; }
  // A rectangle holding every non-blank pixel this rank owns now (not always the tightest).
  const Rect& bounds() const { return bounds_; }
  // A rectangle holding every pixel of the image that may be non-blank since start_frame().
  const Rect& dirty() const { return dirty_; }

 private:
  // Makes the pixels of `region` outside `hole` equal to the source's, where the source or a
  // stale pixel may be non-blank (elsewhere both are blank already).
  void copy_from_source(const Region& region, const Rect& hole) {
    const std::int64_t w = image_->width();
    const Rect area = intersect(region.rect, unite(dirty_, stale_));
    const auto copy = [&](std::int64_t y, std::int64_t x0, std::int64_t x1) {
      if (x1 <= x0) return;
      const Span s = row_span(region, w, y, x0, x1);
      copy_span(image_->data(), source_, s);
      passes_.copied_in += s.count;
    };
    for (std::int64_t y = area.y0; y < area.y1; ++y) {
      if (hole.empty() || y < hole.y0 || y >= hole.y1) {
        copy(y, area.x0, area.x1);
        continue;
      }
      copy(y, area.x0, std::min(area.x1, hole.x0));
      copy(y, std::max(area.x0, hole.x1), area.x1);
    }
  }

  Image<P>* image_;
  const Plan* plan_;
  EncodingKind encoding_;
  Rect bounds_;       // holds every non-blank pixel this rank owns (not always the tightest such)
  Rect send_bounds_;  // bounds_ as the current round began: what its sends are encoded within
  Rect dirty_;
  // A frame started from a source: the pixels this rank owns are the source's until the first
  // message is combined (source_ is then null); stale_ holds what the image may hold from before.
  const P* source_ = nullptr;
  Rect stale_;
  ImageView<P> sending_from_;  // what the current round's sends are encoded from
  RankStats stats_;
  PixelPasses passes_;
};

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

}  // namespace sortlast
