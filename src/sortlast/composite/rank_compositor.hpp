// One rank's part of compositing, round by round, without any communication: encode what a
// round sends, then combine what it receives. The MPI driver moves the messages between these
// steps over a Communicator; the simulator moves them in memory for thousands of virtual ranks.
// Both therefore do exactly the same pixel work in the same order. The rank's Layout (identity
// or interleaved, composite/layout.hpp) decides the order the rounds run in: the caller gives
// the subimage in image order and the plan in image terms, and takes the final piece in image
// order (put_back, copy_result_to) or where it lies in buffer() (the gather, in_buffer).
#pragma once

#include <algorithm>
#include <stdexcept>
#include <utility>
#include <vector>

#include "sortlast/composite/layout.hpp"
#include "sortlast/composite/statistics.hpp"
#include "sortlast/base/clock.hpp"
#include "sortlast/encode/encoding.hpp"
#include "sortlast/schedule/schedule.hpp"

namespace sortlast {

// P is the compositing pixel, W the pixel on the wire. The object works on an image and a plan
// that its owner keeps (the driver's working image across frames, or a virtual rank's
// subimage), and may be reused for any number of frames: start_frame() or start_frame_from()
// begins each.
template <class P, class W>
class RankCompositor {
 public:
  // Works on `image` (width x height, image order; it may be reassigned between frames, to one
  // of that size, and be empty until the first) with `plan` (regions of the image); both must
  // outlive this object. `share` (may be null): a rank compositor of the same image size whose
  // layout's tables this one's may share (the simulator's virtual ranks).
  RankCompositor(Image<P>& image, std::int64_t width, std::int64_t height, const Plan& plan, EncodingKind encoding,
                 int rank, const RankCompositor* share = nullptr)
      : image_(&image), width_(width), height_(height), encoding_(encoding) {
    stats_.rank = rank;
    set_plan(plan, share);
  }

  // Replaces the plan (another visibility order) between frames; the layout keeps its buffer
  // and what it holds when it stays the same.
  void set_plan(const Plan& plan, const RankCompositor* share = nullptr) {
    image_plan_ = &plan;
    if (layout_.choose(plan, encoding_, width_, height_, share ? &share->layout_ : nullptr)) dirty_ = Rect{};
    stats_.stages.resize(plan.rounds.size());
    bounds_ = buffer().bounds();
  }

  // Starts a frame: the image holds this rank's subimage, with every non-blank pixel inside
  // `bounds` (the whole image when not known); finding them took `bounds_seconds` (counted as
  // encoding of the first round, as is an interleaved layout's reorder). Resets the
  // statistics. The encodings that send rectangles find the bounding rectangle of each region
  // of the first round as they reach it, inside `bounds`: each send's as it is encoded, the
  // kept region's as the first message is combined (or when it is next needed), so that no
  // pass over the whole subimage precedes the rounds. An interleaved layout reads the
  // subimage into its row here (Layout::map_in) and reads the image no more.
  void start_frame(const Rect& bounds, double bounds_seconds) { start(nullptr, bounds, bounds_seconds, Rect{}); }

  // As start_frame(bounds, seconds) with no bounds known: the first round finds them.
  void start_frame() { start_frame(Rect{0, 0, width_, height_}, 0); }

  // Starts a frame whose subimage is `source` (the image's size, row-major, every non-blank
  // pixel inside `bounds`), left where it is: the sends are encoded from it, and the first
  // received message is combined with it straight into the image, whose pixels inside `stale`
  // (an earlier frame's) are overwritten or cleared where this rank owns them. `source` must
  // stay unchanged until finish_frame(). (Depth pixels are copied in first, and an interleaved
  // layout reorders the source into its row: Layout::map_in.)
  void start_frame_from(const P* source, const Rect& bounds, double bounds_seconds, const Rect& stale) {
    start(source, bounds, bounds_seconds, stale);
  }

  // Ends the rounds of a frame: this rank's part of the final image (result()) is then in the
  // buffer, even when no message ever reached it, and bounds() holds its non-blank pixels.
  void finish_frame() {
    if (source_ && !is_empty(plan().result)) copy_from_source(plan().result, Rect{});
    else if (finding_) find_owned(plan().result);
    source_ = nullptr;
    finding_ = false;
  }

  // After finish_frame(): puts `piece` (a region of the image that buffer() holds: this rank's
  // result(), or on the root another rank's piece the gather has brought) into the image in
  // image order, and dirty() grows by it. The identity layout's pieces are there already.
  void put_back(const Region& piece) {
    if (!layout_.interleaved()) return;
    image_dirty_ = unite(image_dirty_, layout_.map_out(piece, *image_, *image_, passes_));
  }

  // put_back(result()), timed as compositing of the last round.
  void put_back_result() {
    if (!layout_.interleaved()) return;
    Stopwatch clock;
    put_back(result());
    if (rounds() > 0) stats_.stages.back().t_composite += clock.lap();
  }

  // After the rounds (and finish_frame() for a frame started from a source): writes this rank's
  // final piece into `into` (another image of the image's size) in image order; not timed, not
  // counted.
  void copy_result_to(Image<P>& into) const {
    PixelPasses uncounted;
    layout_.map_out(result(), *image_, into, uncounted);
  }

  // The plan as the rounds run it: its regions as they lie in buffer().
  const Plan& plan() const { return layout_.rounds_plan(*image_plan_); }
  EncodingKind encoding() const { return encoding_; }
  std::size_t rounds() const { return plan().rounds.size(); }
  const Round& round(std::size_t k) const { return plan().rounds[k]; }

  // Begins round k: its sends are encoded from the pixels this rank owns now, whatever it
  // receives in the round meanwhile. Call before encode_send() and composite_receive() of k.
  void begin_round(std::size_t k) {
    const Round& r = plan().rounds[k];
    sending_from_ = source_ ? ImageView<P>(source_, buffer().width(), buffer().height()) : ImageView<P>(buffer());
    // No message reached the kept region of the round before: its bounds are found now, unless
    // that round did nothing at all (a rank waiting out a round keeps what it owned).
    const Round* before = k > 0 ? &plan().rounds[k - 1] : nullptr;
    if (finding_ && before && !(before->sends.empty() && before->receives.empty())) find_owned(before->keep);
    send_bounds_ = bounds_;
    sends_find_ = finding_;  // for every send of the round, whenever its receives are combined
    if (!finding_) bounds_ = intersect(bounds_, r.keep.rect);
    stats_.stages[k].messages_sent = static_cast<std::int64_t>(r.sends.size());
    stats_.stages[k].messages_received = static_cast<std::int64_t>(r.receives.size());
  }

  // Replaces `message` by the message of send i of round k.
  void encode_send(std::size_t k, std::size_t i, Bytes& message) {
    StageStats& stage = stats_.stages[k];
    Stopwatch clock;
    message.clear();
    const Region& region = plan().rounds[k].sends[i].region;
    Rect within = send_bounds_;
    if (sends_find_) {
      // The region's own bounding rectangle: the search reads what the encoder then does not.
      within = bounding_rect(sending_from_, intersect(region.rect, outer_));
      passes_.bounds_scanned += pixel_count(region, outer_, buffer().width()) - pixel_count(region, within, buffer().width());
    }
    encode<W>(encoding_, sending_from_, region, within, message);
    passes_.encoded += pixel_count(region, within, buffer().width());
    stage.bytes_sent += static_cast<std::int64_t>(message.size());
    stage.t_encode += clock.lap();
  }

  // Combines `message`, receive i of round k, into the image. The receives of a round must be
  // combined in plan order. Throws WireError naming the round and the sender for a malformed
  // message.
  void composite_receive(std::size_t k, std::size_t i, std::span<const std::byte> message) {
    const Transfer& t = plan().rounds[k].receives[i];
    const Region& keep = plan().rounds[k].keep;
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
    const bool first_in_place = finding_ && !base;  // the kept pixels' bounds are found after
    Decoded d;
    try {
      d = decode<W>(encoding_, message, buffer(), t.region, mode, base);
    } catch (const WireError& e) {
      throw WireError("round " + std::to_string(k + 1) + ": message from rank " + std::to_string(t.peer) + ": " +
                      e.what());
    }
    if (base) {
      passes_.combined += pixel_count(t.region, d.bounds, buffer().width());
      copy_from_source(keep, d.bounds);  // what the message did not reach
      source_ = nullptr;
    } else {
      passes_.combined += d.pixels;
      if (first_in_place) find_owned(keep, d.bounds);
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
    messages.resize(plan().rounds[k].sends.size());
    for (std::size_t i = 0; i < messages.size(); ++i) encode_send(k, i, messages[i]);
  }
  void composite_round(std::size_t k, std::span<const Bytes> messages) {
    for (std::size_t i = 0; i < plan().rounds[k].receives.size(); ++i) composite_receive(k, i, messages[i]);
  }

  void add_comm_time(std::size_t k, double seconds) { stats_.stages[k].t_comm += seconds; }

  // What the rounds run on: the image (identity layout) or the layout's own row (interleaved),
  // buffer_width() x buffer_height() pixels.
  Image<P>& buffer() { return layout_.buffer(*image_); }
  const Image<P>& buffer() const { return layout_.buffer(*image_); }
  std::int64_t buffer_width() const { return layout_.buffer_width(); }
  std::int64_t buffer_height() const { return layout_.buffer_height(); }
  // Where `piece` (a region of the image) lies in buffer().
  Region in_buffer(const Region& piece) const { return layout_.in_buffer(piece); }

  // This rank's part of the final image, a region of the image.
  const Region& result() const { return image_plan_->result; }
  RankStats& stats() { return stats_; }
  PixelPasses& passes() { return passes_; }
  // A rectangle of buffer() holding every non-blank pixel this rank owns now (not always the
  // tightest).
  const Rect& bounds() const { return bounds_; }
  // A rectangle of buffer() holding every pixel of it that may be non-blank (since start_frame()
  // for the identity layout's image; the interleaved row's, kept across frames, is what the next
  // frame clears). The gather grows it by what lands in buffer().
  Rect& buffer_dirty() { return dirty_; }
  // A rectangle of the image holding every pixel of it that may be non-blank: the image's own
  // from start_frame() (or `stale` of start_frame_from()) on, and what put_back() wrote.
  const Rect& dirty() const { return layout_.interleaved() ? image_dirty_ : dirty_; }

 private:
  // Resets the statistics, maps the subimage in through the layout and begins the frame on what
  // the layout leaves (the source, or the buffer).
  void start(const P* source, const Rect& bounds, double bounds_seconds, const Rect& stale) {
    for (StageStats& s : stats_.stages) s = StageStats{};
    stats_.t_gather = 0;
    stats_.t_frame = 0;
    passes_ = PixelPasses{};
    source_ = nullptr;
    const typename Layout<P>::Start in =
        layout_.map_in(*image_, source, bounds, bounds_seconds, stale, dirty_, passes_);
    image_dirty_ = source ? stale : in.found;
    const Rect whole = buffer().bounds();
    bounds_ = uses_rect(encoding_) ? intersect(in.bounds, whole) : whole;
    outer_ = bounds_;
    finding_ = uses_rect(encoding_) && !plan().rounds.empty();
    dirty_ = intersect(in.bounds, whole);
    // What the layout's start took (a search for the bounds, a reorder) is round 1's encoding.
    if (!stats_.stages.empty()) stats_.stages[0].t_encode += in.bounds_seconds;
    if (!in.source) return;
    source_ = in.source;
    stale_ = stale;
    // While the bounds are being found, the image holds only what is copied or combined into it.
    dirty_ = finding_ ? stale : unite(stale, dirty_);
  }

  // The first non-blank pixel of span `s` of `pixels` and one past the last, as indices of the
  // span ([n, n) when all are blank).
  static std::pair<std::int64_t, std::int64_t> nonblank_part(const P* pixels, const Span& s) {
    const P* p = pixels + s.start;
    const std::int64_t first = first_nonblank(p, s.count, s.step);
    if (first == s.count) return {s.count, s.count};
    if (s.step == 1) return {first, end_of_nonblank(p, s.count)};
    std::int64_t end = s.count;
    while (end > first + 1 && is_blank(p[(end - 1) * s.step])) --end;
    return {first, end};
  }

  // The rectangle of the pixels [lo, hi) of span `s`, which lies in row y of the image.
  Rect span_rect(const Span& s, std::int64_t y, std::int64_t lo, std::int64_t hi) const {
    const std::int64_t row = y * buffer().width();
    return Rect{s.start + lo * s.step - row, y, s.start + (hi - 1) * s.step - row + 1, y + 1};
  }

  // Makes the pixels of `region` outside `hole` equal to the source's, where the source or a
  // stale pixel may be non-blank (elsewhere both are blank already). While the bounds are being
  // found, each row's non-blank part is searched for in the source and only it and the stale
  // pixels are copied; bounds() then holds the region's non-blank pixels (and `hole`).
  void copy_from_source(const Region& region, const Rect& hole) {
    const std::int64_t w = buffer().width();
    if (!finding_) {
      for_each_row_outside(intersect(region.rect, unite(dirty_, stale_)), hole,
                       [&](std::int64_t y, std::int64_t x0, std::int64_t x1) {
                         if (x1 <= x0) return;
                         const Span s = row_span(region, w, y, x0, x1);
                         copy_span(buffer().data(), source_, s);
                         passes_.copied_in += s.count;
                       });
      return;
    }
    Rect found;
    for_each_row_outside(intersect(region.rect, unite(outer_, stale_)), hole, [&](std::int64_t y, std::int64_t x0,
                                                                               std::int64_t x1) {
      if (x1 <= x0) return;
      const Span s = row_span(region, w, y, x0, x1);
      if (s.count == 0) return;
      auto [lo, hi] = y >= outer_.y0 && y < outer_.y1 ? nonblank_part(source_, s)
                                                      : std::pair<std::int64_t, std::int64_t>{s.count, s.count};
      if (hi > lo) found = unite(found, span_rect(s, y, lo, hi));
      // Stale pixels of the row are overwritten too (a strided span: all of it).
      const Rect stale_part = intersect(stale_, Rect{x0, y, x1, y + 1});
      if (!stale_part.empty()) {
        const std::int64_t a = s.step == 1 ? stale_part.x0 - x0 : 0, b = s.step == 1 ? stale_part.x1 - x0 : s.count;
        if (hi > lo) {
          lo = std::min(lo, a);
          hi = std::max(hi, b);
        } else {
          lo = a;
          hi = b;
        }
      }
      passes_.bounds_scanned += s.count - std::max<std::int64_t>(hi - lo, 0);
      if (hi <= lo) return;
      copy_span(buffer().data(), source_, Span{s.start + lo * s.step, hi - lo, s.step});
      passes_.copied_in += hi - lo;
    });
    settle_found(found, hole);
  }

  // Without a source, while the bounds are being found: bounds() comes to hold the non-blank
  // pixels of `region` outside `hole`, searched for in the image, and `hole`.
  void find_owned(const Region& region, const Rect& hole = Rect{}) {
    const std::int64_t w = buffer().width();
    const ImageView<P> view = source_ ? ImageView<P>(source_, w, buffer().height()) : ImageView<P>(buffer());
    Rect found;
    for_each_row_outside(intersect(region.rect, outer_), hole, [&](std::int64_t y, std::int64_t x0, std::int64_t x1) {
      if (x1 <= x0) return;
      const Span s = row_span(region, w, y, x0, x1);
      if (s.count == 0) return;
      const auto [lo, hi] = nonblank_part(view.data(), s);
      if (hi > lo) found = unite(found, span_rect(s, y, lo, hi));
      passes_.bounds_scanned += s.count - (hi - lo);
    });
    settle_found(found, hole);  // with a source: copied in later, within dirty_
  }

  void settle_found(const Rect& found, const Rect& hole) {
    bounds_ = unite(found, hole);
    dirty_ = unite(dirty_, found);
    finding_ = false;
  }

  Image<P>* image_;          // the image, in image order
  std::int64_t width_, height_;
  const Plan* image_plan_ = nullptr;  // the plan in image terms (plan() is the layout's)
  EncodingKind encoding_;
  Layout<P> layout_;
  Rect bounds_;       // holds every non-blank pixel this rank owns (not always the tightest such)
  Rect outer_;        // holds every non-blank pixel of the subimage
  // The first round is finding the bounding rectangles of its regions: bounds_ is not yet known.
  bool finding_ = false;
  bool sends_find_ = false;  // the current round's sends find their regions' bounding rectangles
  Rect send_bounds_;  // bounds_ as the current round began: what its sends are encoded within
  Rect dirty_;        // of buffer()
  Rect image_dirty_;  // of the image, for an interleaved layout (dirty())
  // A frame started from a source: the pixels this rank owns are the source's until the first
  // message is combined (source_ is then null); stale_ holds what the image may hold from before.
  const P* source_ = nullptr;
  Rect stale_;
  ImageView<P> sending_from_;  // what the current round's sends are encoded from
  RankStats stats_;
  PixelPasses passes_;
};

}  // namespace sortlast
