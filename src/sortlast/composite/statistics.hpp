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

  double t_comp() const;  // sum over stages of encode + composite
  double t_comm() const;  // sum over stages of communication
  std::int64_t bytes_sent() const;
  std::int64_t bytes_received() const;
  std::int64_t pixels_composited() const;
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
