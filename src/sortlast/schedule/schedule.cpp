#include "sortlast/schedule/schedule.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace sortlast {

std::string_view remainder_name(Remainder remainder) {
  return remainder == Remainder::telescope ? "telescope" : "fold";
}

Remainder parse_remainder(std::string_view name) {
  if (name == "telescope") return Remainder::telescope;
  if (name == "fold") return Remainder::fold;
  throw std::invalid_argument("unknown remainder strategy '" + std::string(name) + "' (expected telescope or fold)");
}

std::string schedules_by_content() {
  std::string names;
  std::size_t left = 0;
  for (const ScheduleTraits& s : kScheduleTraits) left += s.by_content ? 1 : 0;
  for (const ScheduleTraits& s : kScheduleTraits) {
    if (!s.by_content) continue;
    --left;
    names += std::string(s.name) + (left == 0 ? "" : left == 1 ? " or " : ", ");
  }
  return names;
}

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

Round& round_at(Plan& plan, int k, const Region& owned_before) {
  while (static_cast<int>(plan.rounds.size()) <= k) {
    const Region keep = plan.rounds.empty() ? owned_before : plan.rounds.back().keep;
    plan.rounds.push_back(Round{{}, {}, keep});
  }
  return plan.rounds[static_cast<std::size_t>(k)];
}

const Region& owned_now(const Plan& plan, const Region& initial) {
  return plan.rounds.empty() ? initial : plan.rounds.back().keep;
}

std::vector<int> radix_factors(const ScheduleOptions& options, int ranks) {
  const std::vector<int> factors = options.radix.empty() ? default_radix(ranks) : options.radix;
  long long product = 1;
  std::string listed;
  for (int k : factors) {
    if (k < 1) throw std::invalid_argument("radix " + std::to_string(k) + " is not a positive number");
    product *= k;
    listed += (listed.empty() ? "" : ",") + std::to_string(k);
  }
  if (product != ranks)
    throw std::invalid_argument("radix " + listed + " multiplies to " + std::to_string(product) + ", not to the " +
                                std::to_string(ranks) + " ranks");
  return factors;
}

std::vector<Plan> make_plans(const ScheduleOptions& options, std::int64_t width, std::int64_t height,
                             std::span<const int> order) {
  const int ranks = static_cast<int>(order.size());
  std::vector<Plan> plans;
  plans.reserve(static_cast<std::size_t>(std::max(ranks, 0)));
  for (int r = 0; r < std::max(ranks, 1); ++r) plans.push_back(make_plan(options, width, height, order, r));
  return plans;
}

}  // namespace sortlast
