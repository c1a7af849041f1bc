// One rank's part of compositing, round by round, without any communication: encode what a
// round sends, then combine what it receives. The MPI driver moves the messages between these
// steps over a Communicator; the simulator moves them in memory for thousands of virtual ranks.
// Both therefore do exactly the same pixel work in the same order.
#pragma once

#include <vector>

#include "sortlast/composite/statistics.hpp"
#include "sortlast/composite/stopwatch.hpp"
#include "sortlast/encode/encoding.hpp"
#include "sortlast/image/interleaved_layout.hpp"
#include "sortlast/schedule/schedule.hpp"

namespace sortlast {

// P is the compositing pixel, W the pixel on the wire.
template <class P, class W>
class RankCompositor {
 public:
  // Takes this rank's subimage and plan. For an interleaved plan with an encoding that sends no
  // rectangle (full, rle), the pixels are reordered here, once, so that its rounds work on
  // contiguous ranges (a bounding rectangle is a 2-D notion the reordered row would lose, so the
  // rectangle encodings keep the strided walk). The rectangle encodings find the bounding
  // rectangle of the subimage here, once. Both are timed as encoding of round 1.
  RankCompositor(Image<P> local, const Plan& plan, EncodingKind encoding, int rank)
      : image_(std::move(local)), plan_(plan), encoding_(encoding), bounds_(image_.bounds()) {
    stats_.rank = rank;
    stats_.stages.resize(plan_.rounds.size());
    Stopwatch clock;
    if (plan_.interleave_classes > 1 && !uses_rect(encoding_)) {
      reorder_once();
      bounds_ = image().bounds();
    }
    if (uses_rect(encoding_)) bounds_ = bounding_rect(image());
    initial_bounds_time_ = clock.lap();
  }

  std::size_t rounds() const { return plan_.rounds.size(); }
  const Round& round(std::size_t k) const { return plan_.rounds[k]; }

  // Encodes the sends of round k, one message per send in plan order, into `messages`.
  void encode_round(std::size_t k, std::vector<Bytes>& messages) {
    const Round& r = plan_.rounds[k];
    StageStats& stage = stats_.stages[k];
    Stopwatch clock;
    messages.resize(r.sends.size());
    for (std::size_t i = 0; i < r.sends.size(); ++i) {
      messages[i].clear();
      encode<W>(encoding_, image(), r.sends[i].region, bounds_, messages[i]);
      stage.bytes_sent += static_cast<std::int64_t>(messages[i].size());
    }
    stage.messages_sent = static_cast<std::int64_t>(r.sends.size());
    bounds_ = intersect(bounds_, r.keep.rect);
    stage.t_encode += clock.lap() + (k == 0 ? initial_bounds_time_ : 0);
  }

  // Combines the messages of round k's receives, one per receive in plan order. Throws
  // WireError naming the round and the sender for a malformed message.
  void composite_round(std::size_t k, std::span<const Bytes> messages) {
    const Round& r = plan_.rounds[k];
    StageStats& stage = stats_.stages[k];
    Stopwatch clock;
    for (std::size_t i = 0; i < r.receives.size(); ++i) {
      const Transfer& t = r.receives[i];
      const Combine mode = t.peer_in_front ? Combine::incoming_in_front : Combine::incoming_behind;
      Decoded d;
      try {
        d = decode<W>(encoding_, messages[i], image(), t.region, mode);
      } catch (const WireError& e) {
        throw WireError("round " + std::to_string(k + 1) + ": message from rank " + std::to_string(t.peer) + ": " +
                        e.what());
      }
      bounds_ = unite(bounds_, d.bounds);
      stage.pixels_composited += d.pixels;
      stage.bytes_received += static_cast<std::int64_t>(messages[i].size());
    }
    stage.messages_received = static_cast<std::int64_t>(r.receives.size());
    if (reordered_active_ && k + 1 == plan_.rounds.size()) {  // put the final piece back in image order
      if (!is_empty(plan_.result)) layout_.restore(reordered_, plan_.result.rect.x0, plan_.result.rect.x1, image_);
      reordered_active_ = false;
    }
    stage.t_composite += clock.lap();
  }

  void add_comm_time(std::size_t k, double seconds) { stats_.stages[k].t_comm += seconds; }

  // The image the rounds work on: while an interleaved plan runs, its pixels reordered into one
  // row (and round(k)'s regions are ranges of that row); after the last round, the subimage in
  // image order with the final piece result() in place.
  Image<P>& image() { return reordered_active_ ? reordered_ : image_; }
  const Region& result() const { return result_; }
  RankStats& stats() { return stats_; }

 private:
  // Reorders the subimage by interleave_classes (InterleavedLayout) and turns every region of
  // the plan into the range of the reordered row that holds it.
  void reorder_once() {
    layout_ = InterleavedLayout(image_.pixel_count(), plan_.interleave_classes);
    reordered_ = Image<P>(image_.pixel_count(), 1);
    layout_.reorder(image_, reordered_);
    const auto to_range = [&](Region& region) {
      if (is_empty(region)) return;
      if (region.rect != image_.bounds())
        throw std::logic_error("an interleaved plan holds a region that is not a class of the whole image");
      const auto [first, last] = layout_.range(region.phase, region.stride);
      region = last > first ? Region{{first, 0, last, 1}, 0, 1} : Region{};
    };
    for (Round& r : plan_.rounds) {
      for (Transfer& t : r.sends) to_range(t.region);
      for (Transfer& t : r.receives) to_range(t.region);
      to_range(r.keep);
    }
    to_range(plan_.result);
    reordered_active_ = true;
  }

  Image<P> image_;
  Plan plan_;
  Region result_ = plan_.result;  // in image order
  InterleavedLayout layout_;
  Image<P> reordered_;
  bool reordered_active_ = false;
  EncodingKind encoding_;
  Rect bounds_;  // holds every non-blank pixel this rank owns (not always the tightest such)
  double initial_bounds_time_ = 0;
  RankStats stats_;
};

}  // namespace sortlast
