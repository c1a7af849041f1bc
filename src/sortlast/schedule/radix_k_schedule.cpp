// Radix-k (Peterka et al.): the group's positions are written in mixed radix with digits
// d_1 .. d_r for the rounds' k_1 .. k_r. In round i the k_i members that differ only in digit i
// all own the same region; each splits it into k_i parts, keeps part d_i, and sends part j to
// the member whose digit is j. Members with a smaller digit hold pixels in front. Binary-swap is
// radix-k with every k = 2; direct-send is one round with k = P.
#include "sortlast/schedule/schedule.hpp"

namespace sortlast {

std::vector<int> default_radix(int ranks) {
  std::vector<int> factors;
  int rest = ranks;
  while (rest > 1) {
    int k = 1;
    for (int d = 8; d >= 2; --d)
      if (rest % d == 0) {
        k = d;
        break;
      }
    if (k == 1) {  // no factor up to 8: the smallest prime factor becomes a round of its own
      k = 11;
      while (rest % k != 0) ++k;
    }
    factors.push_back(k);
    rest /= k;
  }
  return factors;
}

void fill_radix_round(Round& r, std::span<const int> group, int base, int digit_weight, int digit,
                      std::span<const Region> parts) {
  const int k = static_cast<int>(parts.size());
  const auto member = [&](int t) { return group[static_cast<std::size_t>(base + t * digit_weight)]; };
  for (int t = 0; t < k; ++t)
    if (t != digit) r.sends.push_back(Transfer{member(t), parts[static_cast<std::size_t>(t)], t < digit});
  const Region& mine = parts[static_cast<std::size_t>(digit)];
  for (int t = digit - 1; t >= 0; --t) r.receives.push_back(Transfer{member(t), mine, true});
  for (int t = digit + 1; t < k; ++t) r.receives.push_back(Transfer{member(t), mine, false});
  r.keep = mine;
}

}  // namespace sortlast
