// What compositing measured: per rank and per stage, and the paper's totals over ranks.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace sortlast {

struct StageStats {
  std::int64_t bytes_sent = 0;
  std::int64_t bytes_received = 0;
  std::int64_t messages_sent = 0;
  std::int64_t messages_received = 0;
  std::int64_t pixels_composited = 0;  // pixels on which "over" ran
  double t_encode = 0;     // seconds spent finding rectangles and encoding messages
  double t_composite = 0;  // seconds spent decoding and compositing received pixels
  double t_comm = 0;       // seconds inside the communicator (waiting included)
};

struct RankStats {
  int rank = 0;
  std::vector<StageStats> stages;
  double t_gather = 0;  // seconds to assemble the final image on the root (this rank's part)
  double t_frame = 0;   // seconds from the common start of the call until this rank's part was done
                        // (on the root: until it held the final image)

  double t_comp() const;       // sum over stages of encode + composite
  double t_encode() const;     // sum over stages of encode
  double t_composite() const;  // sum over stages of composite
  double t_comm() const;  // sum over stages of communication
  std::int64_t bytes_sent() const;
  std::int64_t bytes_received() const;
  std::int64_t pixels_composited() const;
};

// The pixels one call moved through memory on one rank, by pass (a pass over the whole image is
// width * height pixels). Counted from region sizes as the work is done, not pixel by pixel;
// not gathered to the root. docs/performance.md compares these counts with IceT's passes.
struct PixelPasses {
  std::int64_t bounds_scanned = 0;   // read to find bounding rectangles, and read by nothing after
  std::int64_t copied_in = 0;        // the caller's pixels copied into the working image
  std::int64_t cleared = 0;          // stale pixels of an earlier frame set blank
  std::int64_t reordered = 0;        // written into the interleaved order, or restored from it
  std::int64_t encoded = 0;          // read by the rounds' encoders
  std::int64_t combined = 0;         // written by the rounds' decoders
  std::int64_t gather_moved = 0;     // sent or received in place by the gather (by MPI, no pass of ours)
  std::int64_t gather_copied = 0;    // rows packed by a sender, or copied into place on the root
  std::int64_t gather_decoded = 0;   // decoded on the root from a staging buffer
  std::int64_t copied_out = 0;       // copied from the working image into another result buffer

  // Every pass this rank's own code made (gather_moved, done by MPI, left out).
  std::int64_t cpu() const {
    return bounds_scanned + copied_in + cleared + reordered + encoded + combined + gather_copied + gather_decoded +
           copied_out;
  }
};

// The paper's figures: the largest over ranks of t_comp, of t_comm and of their sum, and Mmax,
// the largest over ranks of all bytes received (eq. 8).
struct Summary {
  double t_comp = 0;
  double t_comm = 0;
  double t_total = 0;
  double t_gather = 0;
  double t_frame = 0;  // the largest over ranks: the wall time of the whole call as the user sees it
  std::int64_t m_max = 0;
  std::int64_t bytes_sent = 0;  // all ranks, all stages
};

Summary summarize(const std::vector<RankStats>& ranks);

// Flat encodings of RankStats for sending between ranks.
std::vector<double> serialize(const RankStats& stats);
RankStats deserialize_rank_stats(const std::vector<double>& flat);

// The same without allocating: the length of the record of `stages` stages, and the record of
// `stats` written into `flat` (of that length) or read from it into `into` (whose stages are
// resized, so reuse keeps their storage). Reading throws std::runtime_error for a bad record.
std::size_t serialized_length(std::size_t stages);
void serialize_into(const RankStats& stats, std::span<double> flat);
void deserialize_into(std::span<const double> flat, RankStats& into);

}  // namespace sortlast
