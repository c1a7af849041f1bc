// Parts by content: which part of a radix round's split each member keeps, chosen from every
// rank's bounding rectangle so that as few pixels as possible travel. In a round with digit
// weight w and radix k, the members owning one region are those of one residue class of the
// group's positions modulo w; member j has composited the ranks at positions w * (j / w) ..
// w * (j / w) + w - 1, and its digit is (j / w) mod k. Every member of the class with digit t
// keeps the same part (later rounds need the class's members of one digit to own one region),
// so the choice is a permutation of the parts over the digits, found from
//   score[t][p] = the area of part p that the members with digit t may cover (the union of the
//                 rectangles they have composited, within the region),
// maximising the sum over t of score[t][sigma(t)]: what the members keep rather than send.
// For k = 2 both permutations are compared; for larger k parts go greedily by highest score.
// Ties keep the fixed choice (digit t keeps part t), so blank images plan as without content.
//
// The estimate reads rectangles only: every rank computes the same choice from the same
// rectangles, with no message.
#include <algorithm>

#include "sortlast/schedule/schedule.hpp"

namespace sortlast {

void choose_parts_by_content(std::vector<Region>& parts, std::span<const int> group, std::span<const Rect> content,
                             int digit_weight, const Rect& owned) {
  const int k = static_cast<int>(parts.size());
  if (k < 2) return;
  const int n = static_cast<int>(group.size());
  const int w = digit_weight;
  std::vector<std::int64_t> score(static_cast<std::size_t>(k * k), 0);
  // Block q (positions w q .. w q + w - 1) is what the class's member in it has composited; the
  // blocks are the same for every class of the round, only `owned` differs.
  for (int q = 0; q * w < n; ++q) {  // q = t + k u
    const int t = q % k;
    Rect covered;
    for (int b = 0; b < w; ++b) covered = unite(covered, content[static_cast<std::size_t>(group[static_cast<std::size_t>(w * q + b)])]);
    covered = intersect(covered, owned);
    if (covered.empty()) continue;
    for (int p = 0; p < k; ++p)
      score[static_cast<std::size_t>(t * k + p)] += intersect(covered, parts[static_cast<std::size_t>(p)].rect).area();
  }
  const auto at = [&](int t, int p) { return score[static_cast<std::size_t>(t * k + p)]; };
  std::vector<int> kept(static_cast<std::size_t>(k));
  if (k == 2) {
    const bool swap = at(0, 1) + at(1, 0) > at(0, 0) + at(1, 1);
    kept = {swap ? 1 : 0, swap ? 0 : 1};
  } else {
    std::vector<char> digit_done(static_cast<std::size_t>(k), 0), part_done(static_cast<std::size_t>(k), 0);
    for (int chosen = 0; chosen < k; ++chosen) {
      int best_t = -1, best_p = -1;
      for (int t = 0; t < k; ++t) {
        if (digit_done[static_cast<std::size_t>(t)]) continue;
        for (int p = 0; p < k; ++p) {
          if (part_done[static_cast<std::size_t>(p)]) continue;
          // Highest score first; on a tie the fixed choice (t == p), then the lowest digit and part.
          const bool better = best_t < 0 || at(t, p) > at(best_t, best_p) ||
                              (at(t, p) == at(best_t, best_p) && t == p && best_t != best_p);
          if (better) best_t = t, best_p = p;
        }
      }
      kept[static_cast<std::size_t>(best_t)] = best_p;
      digit_done[static_cast<std::size_t>(best_t)] = 1;
      part_done[static_cast<std::size_t>(best_p)] = 1;
    }
  }
  std::vector<Region> split(parts);
  for (int t = 0; t < k; ++t) parts[static_cast<std::size_t>(t)] = split[static_cast<std::size_t>(kept[static_cast<std::size_t>(t)])];
}

}  // namespace sortlast
