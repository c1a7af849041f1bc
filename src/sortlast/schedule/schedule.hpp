// A schedule says, for one rank, what happens at each stage of compositing: which region it sends
// to whom, which region it receives (and whether the sender is in front), and which region it
// keeps. It knows nothing of pixels or encodings; the driver in composite/ carries plans out.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "sortlast/composite/method.hpp"
#include "sortlast/image/region.hpp"

namespace sortlast {

struct Transfer {
  int peer = 0;
  Region region;               // the pixels that travel
  bool peer_in_front = false;  // for receives: the sender's pixels lie in front of ours
};

// One stage. Receives are listed in an order in which compositing them one after the other
// into the kept region is correct ("over" is associative but not commutative).
struct Round {
  std::vector<Transfer> sends;
  std::vector<Transfer> receives;
  Region keep;  // the region this rank owns after the stage
};

struct Plan {
  std::vector<Round> rounds;
  Region result;  // the piece of the final image this rank owns after the last round
};

// The position of every rank in the front-to-back order: position[rank]. Throws
// std::invalid_argument when `order` is not a permutation of 0..ranks-1.
std::vector<int> positions_of(std::span<const int> order, int ranks);

// Throws std::invalid_argument naming the problem when `schedule` cannot run on `ranks` ranks.
void check_process_count(ScheduleKind schedule, int ranks);

// The plan of `rank` for compositing a width x height image over ranks in `order` (front to back).
Plan make_plan(ScheduleKind schedule, std::int64_t width, std::int64_t height, std::span<const int> order, int rank);

// The pairing shared by the binary-swap schedules: at stage k (k = 0, 1, ...) the rank at
// position j pairs with position j xor 2^k, both split the region they own with `split`, and the
// one whose bit k is clear keeps the first part. Pairing by position means the partner's pixels
// are in front exactly when its position is smaller, for any front-to-back order.
struct RegionSplit {
  Region first, second;
};
Plan binary_swap_plan(ScheduleKind schedule, Region whole, std::span<const int> order, int rank,
                      RegionSplit (*split)(const Region&));

// The schedules, one file each.
Plan halves_plan(std::int64_t width, std::int64_t height, std::span<const int> order, int rank);
Plan interleaved_plan(std::int64_t width, std::int64_t height, std::span<const int> order, int rank);

}  // namespace sortlast
