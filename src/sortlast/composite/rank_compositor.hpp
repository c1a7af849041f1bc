// One rank's part of compositing, round by round, without any communication: encode what a
// round sends, then combine what it receives. The MPI driver moves the messages between these
// steps over a Communicator; the simulator moves them in memory for thousands of virtual ranks.
// Both therefore do exactly the same pixel work in the same order.
#pragma once

#include <vector>

#include "sortlast/composite/statistics.hpp"
#include "sortlast/composite/stopwatch.hpp"
#include "sortlast/encode/encoding.hpp"
#include "sortlast/schedule/schedule.hpp"

namespace sortlast {

// P is the compositing pixel, W the pixel on the wire.
template <class P, class W>
class RankCompositor {
 public:
  // Takes this rank's subimage and plan. The rectangle encodings find the bounding rectangle of
  // the subimage here, once (timed as encoding of the first round).
  RankCompositor(Image<P> local, const Plan& plan, EncodingKind encoding, int rank)
      : image_(std::move(local)), plan_(plan), encoding_(encoding), bounds_(image_.bounds()) {
    stats_.rank = rank;
    stats_.stages.resize(plan_.rounds.size());
    if (uses_rect(encoding_)) {
      Stopwatch clock;
      bounds_ = bounding_rect(image_);
      initial_bounds_time_ = clock.lap();
    }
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
      encode<W>(encoding_, image_, r.sends[i].region, bounds_, messages[i]);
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
        d = decode<W>(encoding_, messages[i], image_, t.region, mode);
      } catch (const WireError& e) {
        throw WireError("round " + std::to_string(k + 1) + ": message from rank " + std::to_string(t.peer) + ": " +
                        e.what());
      }
      bounds_ = unite(bounds_, d.bounds);
      stage.pixels_composited += d.pixels;
      stage.bytes_received += static_cast<std::int64_t>(messages[i].size());
    }
    stage.messages_received = static_cast<std::int64_t>(r.receives.size());
    stage.t_composite += clock.lap();
  }

  void add_comm_time(std::size_t k, double seconds) { stats_.stages[k].t_comm += seconds; }

  Image<P>& image() { return image_; }
  const Region& result() const { return plan_.result; }
  RankStats& stats() { return stats_; }

 private:
  Image<P> image_;
  Plan plan_;
  EncodingKind encoding_;
  Rect bounds_;  // holds every non-blank pixel this rank owns (not always the tightest such)
  double initial_bounds_time_ = 0;
  RankStats stats_;
};

}  // namespace sortlast
