// The plans of every rank built all at once, group by group, as the schedules were first
// written: the independent oracle that make_plan (each rank's own plan, rank_plan.cpp) is held
// to. The library's make_plans is a loop over make_plan. Only tests build this.
#include "schedule_oracle.hpp"

#include <bit>
#include <stdexcept>

namespace sortlast::testing {
namespace {

// Radix-k rounds, from round `first_round` on, for the plans of `group` (ranks front to back,
// all owning `owned` at the start); the product of `factors` must be group.size().
void add_radix_rounds(std::vector<Plan>& plans, std::span<const int> group, std::span<const int> factors,
                      SplitFn split, const Region& owned, int first_round) {
  const int n = static_cast<int>(group.size());
  std::vector<Region> region(static_cast<std::size_t>(n), owned);
  int digit_weight = 1;  // product of the factors of earlier rounds
  for (std::size_t i = 0; i < factors.size(); ++i) {
    const int k = factors[i];
    const int round = first_round + static_cast<int>(i);
    for (int j = 0; j < n; ++j) {
      const int digit = (j / digit_weight) % k;
      const int base = j - digit * digit_weight;  // the member of this round with digit 0
      const std::vector<Region> parts = split(region[static_cast<std::size_t>(j)], k);
      Plan& plan = plans[static_cast<std::size_t>(group[static_cast<std::size_t>(j)])];
      Round& r = round_at(plan, round, region[static_cast<std::size_t>(j)]);
      const auto member = [&](int t) { return group[static_cast<std::size_t>(base + t * digit_weight)]; };
      for (int t = 0; t < k; ++t)
        if (t != digit) r.sends.push_back(Transfer{member(t), parts[static_cast<std::size_t>(t)], t < digit});
      for (int t = digit - 1; t >= 0; --t) r.receives.push_back(Transfer{member(t), parts[static_cast<std::size_t>(digit)], true});
      for (int t = digit + 1; t < k; ++t) r.receives.push_back(Transfer{member(t), parts[static_cast<std::size_t>(digit)], false});
      r.keep = parts[static_cast<std::size_t>(digit)];
    }
    for (int j = 0; j < n; ++j)
      region[static_cast<std::size_t>(j)] =
          plans[static_cast<std::size_t>(group[static_cast<std::size_t>(j)])].rounds[static_cast<std::size_t>(round)].keep;
    digit_weight *= k;
  }
}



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


// Binary-swap of `group` for any size, from round `first_round` on (see the header of
// src/sortlast/schedule/rank_plan.cpp for fold and telescope).
void add_binary_rounds(std::vector<Plan>& plans, std::span<const int> group, SplitFn split, const Region& owned,
                       Remainder remainder, int first_round) {
  const auto n = static_cast<unsigned>(group.size());
  if (std::has_single_bit(n)) return add_power_of_two_rounds(plans, group, split, owned, first_round);
  if (remainder == Remainder::fold) return fold(plans, group, split, owned, first_round);
  telescope(plans, group, split, owned, first_round);
}


}  // namespace

std::vector<Plan> oracle_plans(const ScheduleOptions& options, std::int64_t width, std::int64_t height,
                               std::span<const int> order) {
  const int ranks = static_cast<int>(order.size());
  if (ranks < 1) throw std::invalid_argument("need at least one rank");
  positions_of(order, ranks);
  const Region whole = whole_image(width, height);
  std::vector<Plan> plans(static_cast<std::size_t>(ranks));
  switch (options.kind) {
    case ScheduleKind::halves: add_binary_rounds(plans, order, split_tiles, whole, options.remainder, 0); break;
    case ScheduleKind::interleaved: add_binary_rounds(plans, order, split_interleaved, whole, options.remainder, 0); break;
    case ScheduleKind::interleaved_rows:
      add_binary_rounds(plans, order, split_interleaved_rows, whole, options.remainder, 0);
      break;
    case ScheduleKind::radix_k: add_radix_rounds(plans, order, radix_factors(options, ranks), split_tiles, whole, 0); break;
    case ScheduleKind::direct: {
      const int k = ranks;
      add_radix_rounds(plans, order, std::span<const int>(&k, 1), split_tiles, whole, 0);
      break;
    }
    case ScheduleKind::count: throw std::invalid_argument("not a schedule kind");
  }
  std::size_t rounds = 0;
  for (const Plan& p : plans) rounds = std::max(rounds, p.rounds.size());
  for (Plan& p : plans) {
    if (rounds > 0) round_at(p, static_cast<int>(rounds) - 1, whole);
    p.result = owned_now(p, whole);
    if (options.kind == ScheduleKind::interleaved) p.interleave_classes = std::bit_floor(static_cast<unsigned>(ranks));
  }
  return plans;
}

}  // namespace sortlast::testing
