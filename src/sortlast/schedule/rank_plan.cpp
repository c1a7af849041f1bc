// One rank's plan without the others', found from the rank's own position: the one place each
// schedule is written. Radix-k rounds need only the rank's own chain of regions; the remainders
// need the final pieces of a group, found in O(group size) splits without any plan.
//
// Binary-swap on any number of ranks. A power-of-two group runs radix-k with every k = 2. For
// other sizes, with P2 the largest power of two below P:
//  - fold: in round 0 the ranks at odd positions 1, 3, .., 2 (P - P2) - 1 send their whole image
//    to the rank just in front of them and drop out; the P2 left run binary-swap from round 1.
//  - telescope: the first P2 positions swap in rounds 0 .. log2 P2 - 1 while the P - P2 behind
//    them composite among themselves the same way, recursively; in round log2 P2 each rank
//    behind sends every rank of the front group the part of its piece that rank owns.
//    A smaller group always finishes before the round in which it sends, since its own swap
//    takes fewer rounds.
#include <bit>
#include <stdexcept>
#include <string>

#include "sortlast/schedule/schedule.hpp"

namespace sortlast {
namespace {

int log2_of(int power_of_two) { return std::countr_zero(static_cast<unsigned>(power_of_two)); }

std::vector<int> twos_for(int power_of_two) { return std::vector<int>(static_cast<std::size_t>(log2_of(power_of_two)), 2); }

// The rounds of add_radix_rounds for the member at index `me` of `group` only.
void add_radix_rounds_of(Plan& plan, std::span<const int> group, int me, std::span<const int> factors, SplitFn split,
                         const Region& owned, int first_round, std::span<const Rect> content = {}) {
  Region region = owned;
  int digit_weight = 1;
  for (std::size_t i = 0; i < factors.size(); ++i) {
    const int k = factors[i];
    const int digit = (me / digit_weight) % k;
    const int base = me - digit * digit_weight;
    std::vector<Region> parts = split(region, k);
    if (!content.empty()) choose_parts_by_content(parts, group, content, digit_weight, region.rect);
    Round& r = round_at(plan, first_round + static_cast<int>(i), region);
    fill_radix_round(r, group, base, digit_weight, digit, parts);
    region = r.keep;
    digit_weight *= k;
  }
}

void add_telescope_rounds_of(Plan& plan, std::span<const int> group, int me, SplitFn split, const Region& owned,
                             int first_round) {
  const int n = static_cast<int>(group.size());
  const int p2 = static_cast<int>(std::bit_floor(static_cast<unsigned>(n)));
  const auto front = group.first(static_cast<std::size_t>(p2));
  const auto behind = group.subspan(static_cast<std::size_t>(p2));
  const int merge = first_round + log2_of(p2);
  if (me < p2) {
    add_radix_rounds_of(plan, front, me, twos_for(p2), split, owned, first_round);
    if (behind.empty()) return;
    const Region mine = owned_now(plan, owned);
    const std::vector<Region> pieces = binary_pieces(static_cast<int>(behind.size()), split, owned, Remainder::telescope);
    for (std::size_t b = 0; b < behind.size(); ++b) {
      const Region part = intersect(pieces[b], mine);
      if (!is_empty(part)) round_at(plan, merge, owned).receives.push_back(Transfer{behind[b], part, false});
    }
    return;
  }
  add_telescope_rounds_of(plan, behind, me - p2, split, owned, first_round);
  const Region piece = owned_now(plan, owned);
  Round& out = round_at(plan, merge, owned);
  const std::vector<Region> pieces = radix_pieces(p2, twos_for(p2), split, owned);
  for (std::size_t f = 0; f < front.size(); ++f) {
    const Region part = intersect(piece, pieces[f]);
    if (!is_empty(part)) out.sends.push_back(Transfer{front[f], part, true});
  }
  out.keep = Region{};
}

void add_fold_rounds_of(Plan& plan, std::span<const int> group, int me, SplitFn split, const Region& owned,
                        int first_round) {
  const int n = static_cast<int>(group.size());
  const int p2 = static_cast<int>(std::bit_floor(static_cast<unsigned>(n)));
  const int extra = n - p2;
  Round& r = round_at(plan, first_round, owned);
  if (me < 2 * extra && me % 2 == 1) {
    r.sends.push_back(Transfer{group[static_cast<std::size_t>(me - 1)], owned, true});
    r.keep = Region{};
    return;
  }
  if (me < 2 * extra) r.receives.push_back(Transfer{group[static_cast<std::size_t>(me + 1)], owned, false});
  std::vector<int> kept;
  kept.reserve(static_cast<std::size_t>(p2));
  for (int j = 0; j < n; ++j)
    if (!(j < 2 * extra && j % 2 == 1)) kept.push_back(group[static_cast<std::size_t>(j)]);
  const int my_index = me < 2 * extra ? me / 2 : me - extra;
  add_radix_rounds_of(plan, kept, my_index, twos_for(p2), split, owned, first_round + 1);
}

void add_binary_rounds_of(Plan& plan, std::span<const int> group, int me, SplitFn split, const Region& owned,
                          Remainder remainder) {
  const int n = static_cast<int>(group.size());
  if (std::has_single_bit(static_cast<unsigned>(n))) return add_radix_rounds_of(plan, group, me, twos_for(n), split, owned, 0);
  if (remainder == Remainder::fold) return add_fold_rounds_of(plan, group, me, split, owned, 0);
  add_telescope_rounds_of(plan, group, me, split, owned, 0);
}

// Parts by content are for radix-k and direct-send, with one rectangle per rank.
void check_content(const ScheduleOptions& options, int ranks) {
  if (options.content.empty()) return;
  if (options.kind != ScheduleKind::radix_k && options.kind != ScheduleKind::direct)
    throw std::invalid_argument("parts by content need the radixk or direct schedule, not " +
                                std::string(schedule_name(options.kind)));
  if (static_cast<int>(options.content.size()) != ranks)
    throw std::invalid_argument("parts by content got " + std::to_string(options.content.size()) +
                                " rectangles for " + std::to_string(ranks) + " ranks");
}

int binary_round_count(int ranks) {
  const int p2 = static_cast<int>(std::bit_floor(static_cast<unsigned>(ranks)));
  return log2_of(p2) + (p2 == ranks ? 0 : 1);
}

}  // namespace

std::vector<Region> radix_pieces(int members, std::span<const int> factors, SplitFn split, const Region& owned,
                                 std::span<const int> group, std::span<const Rect> content) {
  std::vector<Region> region(static_cast<std::size_t>(members), owned);
  int digit_weight = 1;
  for (const int k : factors) {
    for (int base = 0; base < members; ++base) {
      if ((base / digit_weight) % k != 0) continue;  // one split per set of members sharing a region
      std::vector<Region> parts = split(region[static_cast<std::size_t>(base)], k);
      if (!content.empty())
        choose_parts_by_content(parts, group, content, digit_weight, region[static_cast<std::size_t>(base)].rect);
      for (int t = 0; t < k; ++t) region[static_cast<std::size_t>(base + t * digit_weight)] = parts[static_cast<std::size_t>(t)];
    }
    digit_weight *= k;
  }
  return region;
}

std::vector<Region> binary_pieces(int members, SplitFn split, const Region& owned, Remainder remainder) {
  const int p2 = static_cast<int>(std::bit_floor(static_cast<unsigned>(members)));
  const std::vector<Region> front = radix_pieces(p2, twos_for(p2), split, owned);
  if (p2 == members || remainder == Remainder::telescope) {
    std::vector<Region> pieces(static_cast<std::size_t>(members));  // ranks behind the front end empty
    std::copy(front.begin(), front.end(), pieces.begin());
    return pieces;
  }
  const int extra = members - p2;
  std::vector<Region> pieces(static_cast<std::size_t>(members));
  for (int j = 0; j < members; ++j)
    if (!(j < 2 * extra && j % 2 == 1)) pieces[static_cast<std::size_t>(j)] = front[static_cast<std::size_t>(j < 2 * extra ? j / 2 : j - extra)];
  return pieces;
}

SplitFn binary_split(ScheduleKind kind) {
  switch (kind) {
    case ScheduleKind::halves: return split_tiles;
    case ScheduleKind::interleaved: return split_interleaved;
    case ScheduleKind::interleaved_rows: return split_interleaved_rows;
    default: throw std::invalid_argument("schedule '" + std::string(schedule_name(kind)) + "' is not binary-swap");
  }
}

Plan make_plan(const ScheduleOptions& options, std::int64_t width, std::int64_t height, std::span<const int> order,
               int rank) {
  const int ranks = static_cast<int>(order.size());
  if (ranks < 1) throw std::invalid_argument("need at least one rank");
  if (rank < 0 || rank >= ranks)
    throw std::invalid_argument("rank " + std::to_string(rank) + " is not one of the " + std::to_string(ranks) + " ranks");
  const int me = positions_of(order, ranks)[static_cast<std::size_t>(rank)];
  check_content(options, ranks);
  const Region whole = whole_image(width, height);
  Plan plan;
  int rounds = 0;
  switch (options.kind) {
    case ScheduleKind::halves:
    case ScheduleKind::interleaved:
    case ScheduleKind::interleaved_rows: {
      add_binary_rounds_of(plan, order, me, binary_split(options.kind), whole, options.remainder);
      rounds = binary_round_count(ranks);
      break;
    }
    case ScheduleKind::radix_k: {
      const std::vector<int> factors = radix_factors(options, ranks);
      add_radix_rounds_of(plan, order, me, factors, split_tiles, whole, 0, options.content);
      rounds = static_cast<int>(factors.size());
      break;
    }
    case ScheduleKind::direct: {
      const int k = ranks;
      add_radix_rounds_of(plan, order, me, std::span<const int>(&k, 1), split_tiles, whole, 0, options.content);
      rounds = 1;
      break;
    }
    case ScheduleKind::count: throw std::invalid_argument("not a schedule kind");
  }
  if (rounds > 0) round_at(plan, rounds - 1, whole);
  plan.result = owned_now(plan, whole);
  if (options.kind == ScheduleKind::interleaved) plan.interleave_classes = std::bit_floor(static_cast<unsigned>(ranks));
  return plan;
}

std::vector<Region> final_regions(const ScheduleOptions& options, std::int64_t width, std::int64_t height,
                                  std::span<const int> order) {
  const int ranks = static_cast<int>(order.size());
  if (ranks < 1) throw std::invalid_argument("need at least one rank");
  positions_of(order, ranks);
  check_content(options, ranks);
  const Region whole = whole_image(width, height);
  std::vector<Region> by_position;
  switch (options.kind) {
    case ScheduleKind::halves:
    case ScheduleKind::interleaved:
    case ScheduleKind::interleaved_rows:
      by_position = binary_pieces(ranks, binary_split(options.kind), whole, options.remainder);
      break;
    case ScheduleKind::radix_k:
      by_position = radix_pieces(ranks, radix_factors(options, ranks), split_tiles, whole, order, options.content);
      break;
    case ScheduleKind::direct: {
      const int k = ranks;
      by_position = radix_pieces(ranks, std::span<const int>(&k, 1), split_tiles, whole, order, options.content);
      break;
    }
    case ScheduleKind::count: throw std::invalid_argument("not a schedule kind");
  }
  std::vector<Region> by_rank(static_cast<std::size_t>(ranks));
  for (int j = 0; j < ranks; ++j) by_rank[static_cast<std::size_t>(order[static_cast<std::size_t>(j)])] = by_position[static_cast<std::size_t>(j)];
  return by_rank;
}

}  // namespace sortlast
