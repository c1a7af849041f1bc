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

// The fold remainder on a group of n members, P2 the largest power of two <= n: the members at
// positions 1, 3, .., 2 (n - P2) - 1 hand their whole image to the one just in front and drop out;
// the P2 others run the power-of-two schedule in their order.
struct Fold {
  int extra;  // n - P2, the members that drop out
  explicit Fold(int n) : extra(n - static_cast<int>(std::bit_floor(static_cast<unsigned>(n)))) {}
  bool drops(int j) const { return j < 2 * extra && j % 2 == 1; }
  int kept_index(int j) const { return j < 2 * extra ? j / 2 : j - extra; }  // among those kept
};

void add_fold_rounds_of(Plan& plan, std::span<const int> group, int me, SplitFn split, const Region& owned,
                        int first_round) {
  const int n = static_cast<int>(group.size());
  const Fold fold(n);
  Round& r = round_at(plan, first_round, owned);
  if (fold.drops(me)) {
    r.sends.push_back(Transfer{group[static_cast<std::size_t>(me - 1)], owned, true});
    r.keep = Region{};
    return;
  }
  if (me + 1 < n && fold.drops(me + 1))
    r.receives.push_back(Transfer{group[static_cast<std::size_t>(me + 1)], owned, false});
  std::vector<int> kept;
  kept.reserve(static_cast<std::size_t>(n - fold.extra));
  for (int j = 0; j < n; ++j)
    if (!fold.drops(j)) kept.push_back(group[static_cast<std::size_t>(j)]);
  add_radix_rounds_of(plan, kept, fold.kept_index(me), twos_for(n - fold.extra), split, owned, first_round + 1);
}

void add_binary_rounds_of(Plan& plan, std::span<const int> group, int me, SplitFn split, const Region& owned,
                          Remainder remainder) {
  const int n = static_cast<int>(group.size());
  if (std::has_single_bit(static_cast<unsigned>(n))) return add_radix_rounds_of(plan, group, me, twos_for(n), split, owned, 0);
  if (remainder == Remainder::fold) return add_fold_rounds_of(plan, group, me, split, owned, 0);
  add_telescope_rounds_of(plan, group, me, split, owned, 0);
}

// The row of `kind`; throws std::invalid_argument for a value that is not a kind.
const ScheduleTraits& row_of(ScheduleKind kind) {
  if (static_cast<std::size_t>(kind) >= kScheduleKindCount) throw std::invalid_argument("not a schedule kind");
  return traits(kind);
}

// Parts by content are for the schedules whose row takes them, with one rectangle per rank.
void check_content(const ScheduleOptions& options, int ranks) {
  if (options.content.empty()) return;
  if (!row_of(options.kind).by_content)
    throw std::invalid_argument("parts by content need the " + schedules_by_content() + " schedule, not " +
                                std::string(schedule_name(options.kind)));
  if (static_cast<int>(options.content.size()) != ranks)
    throw std::invalid_argument("parts by content got " + std::to_string(options.content.size()) +
                                " rectangles for " + std::to_string(ranks) + " ranks");
}

// The order's size after the checks every plan and every set of pieces needs.
int checked_ranks(const ScheduleOptions& options, std::span<const int> order) {
  const int ranks = static_cast<int>(order.size());
  if (ranks < 1) throw std::invalid_argument("need at least one rank");
  row_of(options.kind);
  positions_of(order, ranks);
  check_content(options, ranks);
  return ranks;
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
  const Fold fold(members);
  std::vector<Region> pieces(static_cast<std::size_t>(members));
  for (int j = 0; j < members; ++j)
    if (!fold.drops(j)) pieces[static_cast<std::size_t>(j)] = front[static_cast<std::size_t>(fold.kept_index(j))];
  return pieces;
}

int binary_rounds(Plan& plan, const ScheduleOptions& options, std::span<const int> order, int me, SplitFn split,
                  const Region& whole) {
  add_binary_rounds_of(plan, order, me, split, whole, options.remainder);
  return binary_round_count(static_cast<int>(order.size()));
}

int radix_rounds(Plan& plan, const ScheduleOptions& options, std::span<const int> order, int me, SplitFn split,
                 const Region& whole) {
  const std::vector<int> factors = radix_factors(options, static_cast<int>(order.size()));
  add_radix_rounds_of(plan, order, me, factors, split, whole, 0, options.content);
  return static_cast<int>(factors.size());
}

int direct_rounds(Plan& plan, const ScheduleOptions& options, std::span<const int> order, int me, SplitFn split,
                  const Region& whole) {
  const int k = static_cast<int>(order.size());
  add_radix_rounds_of(plan, order, me, std::span<const int>(&k, 1), split, whole, 0, options.content);
  return 1;
}

std::vector<Region> binary_final_pieces(const ScheduleOptions& options, std::span<const int> order, SplitFn split,
                                        const Region& whole) {
  return binary_pieces(static_cast<int>(order.size()), split, whole, options.remainder);
}

std::vector<Region> radix_final_pieces(const ScheduleOptions& options, std::span<const int> order, SplitFn split,
                                       const Region& whole) {
  const int ranks = static_cast<int>(order.size());
  return radix_pieces(ranks, radix_factors(options, ranks), split, whole, order, options.content);
}

std::vector<Region> direct_final_pieces(const ScheduleOptions& options, std::span<const int> order, SplitFn split,
                                        const Region& whole) {
  const int k = static_cast<int>(order.size());
  return radix_pieces(k, std::span<const int>(&k, 1), split, whole, order, options.content);
}

Plan make_plan(const ScheduleOptions& options, std::int64_t width, std::int64_t height, std::span<const int> order,
               int rank) {
  const int ranks = checked_ranks(options, order);
  if (rank < 0 || rank >= ranks)
    throw std::invalid_argument("rank " + std::to_string(rank) + " is not one of the " + std::to_string(ranks) + " ranks");
  const int me = positions_of(order, ranks)[static_cast<std::size_t>(rank)];
  const ScheduleTraits& row = traits(options.kind);
  const Region whole = whole_image(width, height);
  Plan plan;
  const int rounds = row.rounds(plan, options, order, me, row.split, whole);
  if (rounds > 0) round_at(plan, rounds - 1, whole);
  plan.result = owned_now(plan, whole);
  if (row.interleaves) plan.interleave_classes = std::bit_floor(static_cast<unsigned>(ranks));
  return plan;
}

std::vector<Region> final_regions(const ScheduleOptions& options, std::int64_t width, std::int64_t height,
                                  std::span<const int> order) {
  const int ranks = checked_ranks(options, order);
  const ScheduleTraits& row = traits(options.kind);
  const std::vector<Region> by_position = row.pieces(options, order, row.split, whole_image(width, height));
  std::vector<Region> by_rank(static_cast<std::size_t>(ranks));
  for (int j = 0; j < ranks; ++j) by_rank[static_cast<std::size_t>(order[static_cast<std::size_t>(j)])] = by_position[static_cast<std::size_t>(j)];
  return by_rank;
}

}  // namespace sortlast
