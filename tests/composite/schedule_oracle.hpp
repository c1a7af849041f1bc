// The all-ranks schedule builder kept in the tests as the oracle for make_plan.
#pragma once

#include <span>
#include <vector>

#include "sortlast/schedule/schedule.hpp"

namespace sortlast::testing {

// The plans of all ranks (indexed by rank), built group by group independently of make_plan;
// throws std::invalid_argument as make_plan does for options the process count does not allow.
std::vector<Plan> oracle_plans(const ScheduleOptions& options, std::int64_t width, std::int64_t height,
                               std::span<const int> order);

}  // namespace sortlast::testing
