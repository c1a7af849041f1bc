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

#include "sortlast/schedule/schedule.hpp"

namespace sortlast {
namespace {

int log2_of(int power_of_two) { return std::countr_zero(static_cast<unsigned>(power_of_two)); }

void add_power_of_two_rounds(std::vector<Plan>& plans, std::span<const int> group, SplitFn split, const Region& owned,
                             int first_round) {
  const std::vector<int> twos(static_cast<std::size_t>(log2_of(static_cast<int>(group.size()))), 2);
  add_radix_rounds(plans, group, twos, split, owned, first_round);
}

void fold(std::vector<Plan>& plans, std::span<const int> group, SplitFn split, const Region& owned, int first_round) {
  const int n = static_cast<int>(group.size());
  const int p2 = static_cast<int>(std::bit_floor(static_cast<unsigned>(n)));
  const int extra = n - p2;
  std::vector<int> kept;
  for (int j = 0; j < n; ++j) {
    const int rank = group[static_cast<std::size_t>(j)];
    if (j < 2 * extra && j % 2 == 1) {
      Round& r = round_at(plans[static_cast<std::size_t>(rank)], first_round, owned);
      r.sends.push_back(Transfer{group[static_cast<std::size_t>(j - 1)], owned, true});
      r.keep = Region{};
    } else {
      Round& r = round_at(plans[static_cast<std::size_t>(rank)], first_round, owned);
      if (j < 2 * extra) r.receives.push_back(Transfer{group[static_cast<std::size_t>(j + 1)], owned, false});
      kept.push_back(rank);
    }
  }
  add_power_of_two_rounds(plans, kept, split, owned, first_round + 1);
}

void telescope(std::vector<Plan>& plans, std::span<const int> group, SplitFn split, const Region& owned,
               int first_round) {
  const int n = static_cast<int>(group.size());
  const int p2 = static_cast<int>(std::bit_floor(static_cast<unsigned>(n)));
  const auto front = group.first(static_cast<std::size_t>(p2));
  const auto behind = group.subspan(static_cast<std::size_t>(p2));
  add_power_of_two_rounds(plans, front, split, owned, first_round);
  if (behind.empty()) return;
  telescope(plans, behind, split, owned, first_round);

  const int merge = first_round + log2_of(p2);
  for (int sender : behind) {
    Plan& from = plans[static_cast<std::size_t>(sender)];
    const Region piece = owned_now(from, owned);
    Round& out = round_at(from, merge, owned);
    for (int receiver : front) {
      Plan& to = plans[static_cast<std::size_t>(receiver)];
      const Region part = intersect(piece, owned_now(to, owned));
      if (is_empty(part)) continue;
      out.sends.push_back(Transfer{receiver, part, true});
      round_at(to, merge, owned).receives.push_back(Transfer{sender, part, false});
    }
    out.keep = Region{};
  }
}

}  // namespace

void add_binary_rounds(std::vector<Plan>& plans, std::span<const int> group, SplitFn split, const Region& owned,
                       Remainder remainder, int first_round) {
  const auto n = static_cast<unsigned>(group.size());
  if (std::has_single_bit(n)) return add_power_of_two_rounds(plans, group, split, owned, first_round);
  if (remainder == Remainder::fold) return fold(plans, group, split, owned, first_round);
  telescope(plans, group, split, owned, first_round);
}

}  // namespace sortlast
