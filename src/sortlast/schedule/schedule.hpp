// A schedule says, for every rank, what happens at each round of compositing: which regions it
// sends to whom, which regions it receives (and whether the sender is in front), and which
// region it keeps. It knows nothing of pixels or encodings; composite/ carries plans out.
//
// All plans of one run have the same number of rounds, and a message sent in round k is
// received in round k, so that ranks can run the rounds in lock step (over MPI, or all in one
// process in the simulator). A rank with nothing to do in a round has an empty round.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "sortlast/image/region.hpp"
#include "sortlast/schedule/schedule_kind.hpp"

namespace sortlast {

struct Transfer {
  int peer = 0;
  Region region;               // the pixels that travel
  bool peer_in_front = false;  // the peer's pixels lie in front of this rank's
  friend bool operator==(const Transfer&, const Transfer&) = default;
};

// One round. Receives are listed in an order in which compositing them one after the other
// into the kept region is correct ("over" is associative but not commutative): senders in front
// nearest first, then senders behind nearest first.
struct Round {
  std::vector<Transfer> sends;
  std::vector<Transfer> receives;
  Region keep;  // the region this rank owns after the round
  friend bool operator==(const Round&, const Round&) = default;
};

struct Plan {
  std::vector<Round> rounds;
  Region result;  // the piece of the final image this rank owns after the last round
  // When > 1 (the interleaved schedule: the largest power of two <= P), every region is a class
  // of the linear index modulo a divisor of this, and with an encoding that sends no rectangle
  // the rounds run on the pixels reordered once by InterleavedLayout with this many classes
  // (image/interleaved_layout.hpp).
  std::int64_t interleave_classes = 1;
  friend bool operator==(const Plan&, const Plan&) = default;
};

// How the binary schedules (bs, bsi) run on a process count that is not a power of two.
enum class Remainder {
  telescope,  // the largest power-of-two group swaps; the rest composites among itself (the
              // same way, recursively) and sends its pieces into the group's
  fold,       // the extra ranks first hand their whole image to a neighbour, then the
              // power-of-two schedule runs
};

std::string_view remainder_name(Remainder remainder);
Remainder parse_remainder(std::string_view name);  // telescope or fold; throws otherwise

// The names of the schedules that take parts by content, from the table: "radixk or direct".
std::string schedules_by_content();

struct ScheduleOptions {
  ScheduleKind kind = ScheduleKind::halves;
  Remainder remainder = Remainder::telescope;
  std::vector<int> radix = {};  // radixk: k of each round, product = P; empty = default_radix(P)
  // radixk and direct: every rank's bounding rectangle (indexed by rank; empty = not used). When
  // given, each round's parts go to its members by content (choose_parts_by_content), so that
  // each member keeps the part it covers most; otherwise member j keeps part j.
  std::vector<Rect> content = {};
};

// The position of every rank in the front-to-back order: position[rank]. Throws
// std::invalid_argument when `order` is not a permutation of 0..ranks-1.
std::vector<int> positions_of(std::span<const int> order, int ranks);

// Radix-k's default rounds for `ranks`: factors of at most 8 where P allows (8 x 8 for 64, 6 x 2
// for 12), a prime factor above 8 as a round of its own.
std::vector<int> default_radix(int ranks);

// The plans of all ranks (indexed by rank) for compositing a width x height image over the
// ranks in `order`, front to back: make_plan for each rank (only the simulator needs them all).
// Throws std::invalid_argument naming the problem for options the process count does not allow
// (a radix whose product is not P, P < 1).
std::vector<Plan> make_plans(const ScheduleOptions& options, std::int64_t width, std::int64_t height,
                             std::span<const int> order);

// The plan of `rank` alone: the schedule, written once, per rank, computed from the rank's own
// position without building the other plans: O(P + the rank's own transfers) work, not O(P^2) for
// direct-send. Throws as make_plans does, and for a rank outside 0..P-1 (rank_plan.cpp).
Plan make_plan(const ScheduleOptions& options, std::int64_t width, std::int64_t height, std::span<const int> order,
               int rank);

// Every rank's final piece (make_plans(...)[r].result, indexed by rank) without any plan: what a
// gather on one rank needs to place the pieces. O(P log P) region splits (rank_plan.cpp).
std::vector<Region> final_regions(const ScheduleOptions& options, std::int64_t width, std::int64_t height,
                                  std::span<const int> order);

// --- Building blocks, one file each ---------------------------------------------------------

// The radix of each round for `ranks` under `options` (its radix, or default_radix). Throws
// std::invalid_argument for a non-positive radix or one whose product is not `ranks`.
std::vector<int> radix_factors(const ScheduleOptions& options, int ranks);  // schedule.cpp

// The final region of each member (by index) of a group of `members` all owning `owned` after
// radix-k rounds of `factors` (with parts by `content` when it is not empty: `group` then lists
// the members' ranks), or after binary-swap with `remainder` (rank_plan.cpp).
std::vector<Region> radix_pieces(int members, std::span<const int> factors, SplitFn split, const Region& owned,
                                 std::span<const int> group = {}, std::span<const Rect> content = {});
std::vector<Region> binary_pieces(int members, SplitFn split, const Region& owned, Remainder remainder);

// Fills `r`, the round of the member with digit `digit` among the k = parts.size() members
// group[base + t * digit_weight] of one radix round, part t for member t: its sends of the other
// parts, its receives of its own part (members in front nearest first, then those behind) and
// the part it keeps (radix_k_schedule.cpp).
void fill_radix_round(Round& r, std::span<const int> group, int base, int digit_weight, int digit,
                      std::span<const Region> parts);

// Reorders `parts`, the split of `owned` in a radix round of digit weight `digit_weight` over
// `group` (ranks by position), so that parts[t] is the part the members with digit t keep, chosen
// from `content` (every rank's bounding rectangle, by rank) to keep the most pixels where they
// are (content_parts.cpp).
void choose_parts_by_content(std::vector<Region>& parts, std::span<const int> group, std::span<const Rect> content,
                             int digit_weight, const Rect& owned);

// The round `k` of `plan`, adding empty rounds (keeping what the plan owns) up to it.
Round& round_at(Plan& plan, int k, const Region& owned_before);

// What `plan` owns after its last round so far (`initial` when it has none).
const Region& owned_now(const Plan& plan, const Region& initial);

}  // namespace sortlast
