// The vocabulary of schedule/: the kinds of schedule, each kind's properties in one table.
// Adding a kind means one enumerator and one table row; the static_assert below refuses a table
// that misses a kind or lists them out of enumerator order.
#pragma once

#include <array>
#include <cstddef>
#include <string_view>

namespace sortlast {

enum class ScheduleKind {
  halves,       // `bs`: binary-swap, the owned rectangle split in two halves at every stage
  interleaved,  // `bsi`: binary-swap over interleaved pixels (static load balance)
  interleaved_rows,  // `bsir`: binary-swap over interleaved rows (the same balance, by rows)
  radix_k,      // `radixk`: rounds of k partners, each owning 1/k of the group's rectangle
  direct,       // `direct`: direct-send, one round in which every rank owns 1/P of the image
  count         // not a kind: the number of kinds (keep it last)
};

struct ScheduleTraits {
  ScheduleKind kind;
  std::string_view name;  // as users type it: `<name>-<encoding>`
  bool binary;            // binary-swap: needs a Remainder strategy when P is not a power of two
};

inline constexpr std::size_t kScheduleKindCount = static_cast<std::size_t>(ScheduleKind::count);

inline constexpr std::array<ScheduleTraits, kScheduleKindCount> kScheduleTraits{{
    {ScheduleKind::halves, "bs", true},
    {ScheduleKind::interleaved, "bsi", true},
    {ScheduleKind::interleaved_rows, "bsir", true},
    {ScheduleKind::radix_k, "radixk", false},
    {ScheduleKind::direct, "direct", false},
}};

namespace detail {

constexpr bool schedule_rows_in_order() {
  for (std::size_t i = 0; i < kScheduleTraits.size(); ++i)
    if (static_cast<std::size_t>(kScheduleTraits[i].kind) != i || kScheduleTraits[i].name.empty()) return false;
  return true;
}

}  // namespace detail

static_assert(detail::schedule_rows_in_order(), "kScheduleTraits needs one row per ScheduleKind, in enumerator order");

// The properties of `kind` (which must not be ScheduleKind::count).
constexpr const ScheduleTraits& traits(ScheduleKind kind) { return kScheduleTraits[static_cast<std::size_t>(kind)]; }

constexpr std::string_view schedule_name(ScheduleKind kind) { return traits(kind).name; }

}  // namespace sortlast
