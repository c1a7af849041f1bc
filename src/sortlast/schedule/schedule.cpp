#include "sortlast/schedule/schedule.hpp"

#include <stdexcept>
#include <string>

namespace sortlast {

std::vector<int> positions_of(std::span<const int> order, int ranks) {
  if (static_cast<int>(order.size()) != ranks)
    throw std::invalid_argument("visibility order lists " + std::to_string(order.size()) + " ranks but there are " +
                                std::to_string(ranks));
  std::vector<int> position(static_cast<std::size_t>(ranks), -1);
  for (std::size_t j = 0; j < order.size(); ++j) {
    const int r = order[j];
    if (r < 0 || r >= ranks || position[r] != -1)
      throw std::invalid_argument("visibility order is not a permutation of the ranks (at entry " + std::to_string(j) +
                                  ": " + std::to_string(r) + ")");
    position[r] = static_cast<int>(j);
  }
  return position;
}

void check_process_count(ScheduleKind schedule, int ranks) {
  if (ranks < 1) throw std::invalid_argument("need at least one rank");
  if ((ranks & (ranks - 1)) != 0)
    throw std::invalid_argument("schedule '" + std::string(schedule_name(schedule)) + "' needs a power-of-two number of ranks, got " +
                                std::to_string(ranks));
}

Plan binary_swap_plan(ScheduleKind schedule, Region whole, std::span<const int> order, int rank,
                      RegionSplit (*split)(const Region&)) {
  const int ranks = static_cast<int>(order.size());
  check_process_count(schedule, ranks);
  const std::vector<int> position = positions_of(order, ranks);
  const int me = position[rank];

  Plan plan;
  Region owned = whole;
  for (int bit = 1; bit < ranks; bit <<= 1) {
    const int partner_position = me ^ bit;
    const RegionSplit parts = split(owned);
    const bool keep_first = (me & bit) == 0;
    const Region& keep = keep_first ? parts.first : parts.second;
    const Region& give = keep_first ? parts.second : parts.first;
    const int partner = order[partner_position];
    const bool partner_in_front = partner_position < me;
    plan.rounds.push_back(Round{{Transfer{partner, give, partner_in_front}},
                                {Transfer{partner, keep, partner_in_front}}, keep});
    owned = keep;
  }
  plan.result = owned;
  return plan;
}

Plan make_plan(ScheduleKind schedule, std::int64_t width, std::int64_t height, std::span<const int> order, int rank) {
  switch (schedule) {
    case ScheduleKind::halves: return halves_plan(width, height, order, rank);
    case ScheduleKind::interleaved: return interleaved_plan(width, height, order, rank);
  }
  throw std::logic_error("unknown schedule");
}

}  // namespace sortlast
