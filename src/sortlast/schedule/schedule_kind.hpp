// The vocabulary of schedule/: the kinds of schedule, each kind's behaviour in one table row: how a
// round splits a region, the rounds of one rank's plan, every rank's final piece, and whether the
// parts go to the members by content. Adding a kind means one enumerator and one table row; the
// static_assert below refuses a table that misses a kind, lists them out of enumerator order or
// leaves a behaviour out. Nothing outside the table asks which kind a schedule is.
#pragma once

#include <array>
#include <cstddef>
#include <span>
#include <string_view>
#include <vector>

#include "sortlast/image/region.hpp"

namespace sortlast {

struct Plan;
struct ScheduleOptions;

enum class ScheduleKind {
  halves,       // `bs`: binary-swap, the owned rectangle split in two halves at every stage
  interleaved,  // `bsi`: binary-swap over interleaved pixels (static load balance)
  interleaved_rows,  // `bsir`: binary-swap over interleaved rows (the same balance, by rows)
  radix_k,      // `radixk`: rounds of k partners, each owning 1/k of the group's rectangle
  direct,       // `direct`: direct-send, one round in which every rank owns 1/P of the image
  count         // not a kind: the number of kinds (keep it last)
};

// Splits a region into k parts for the k members of a round, part j for member j.
using SplitFn = std::vector<Region> (*)(const Region& owned, int k);
std::vector<Region> split_tiles(const Region& owned, int k);             // halves_schedule.cpp
std::vector<Region> split_interleaved(const Region& owned, int k);       // interleaved_schedule.cpp
std::vector<Region> split_interleaved_rows(const Region& owned, int k);  // interleaved_schedule.cpp

// Adds the rounds of the rank at position `me` of `order` (front to back) to `plan`, splitting
// with `split` from `whole`; returns the number of rounds every plan of the run has. Throws
// std::invalid_argument for options the process count does not allow (rank_plan.cpp).
using RoundsFn = int (*)(Plan& plan, const ScheduleOptions& options, std::span<const int> order, int me, SplitFn split,
                         const Region& whole);
int binary_rounds(Plan&, const ScheduleOptions&, std::span<const int>, int, SplitFn, const Region&);  // with a Remainder
int radix_rounds(Plan&, const ScheduleOptions&, std::span<const int>, int, SplitFn, const Region&);   // options.radix
int direct_rounds(Plan&, const ScheduleOptions&, std::span<const int>, int, SplitFn, const Region&);  // one round of P

// Every position's final piece (indexed by position in `order`) without any plan, splitting with
// `split` from `whole`. Throws as the rounds do (rank_plan.cpp).
using PiecesFn = std::vector<Region> (*)(const ScheduleOptions& options, std::span<const int> order, SplitFn split,
                                         const Region& whole);
std::vector<Region> binary_final_pieces(const ScheduleOptions&, std::span<const int>, SplitFn, const Region&);
std::vector<Region> radix_final_pieces(const ScheduleOptions&, std::span<const int>, SplitFn, const Region&);
std::vector<Region> direct_final_pieces(const ScheduleOptions&, std::span<const int>, SplitFn, const Region&);

struct ScheduleTraits {
  ScheduleKind kind;
  std::string_view name;  // as users type it: `<name>-<encoding>`
  SplitFn split;          // how a round splits a region among its members
  RoundsFn rounds;        // one rank's rounds
  PiecesFn pieces;        // every rank's final piece
  bool by_content;        // takes parts by content (ScheduleOptions::content)
  bool interleaves;       // its regions are classes of the linear index (Plan::interleave_classes)
};

inline constexpr std::size_t kScheduleKindCount = static_cast<std::size_t>(ScheduleKind::count);

inline constexpr std::array<ScheduleTraits, kScheduleKindCount> kScheduleTraits{{
    {ScheduleKind::halves, "bs", split_tiles, binary_rounds, binary_final_pieces, false, false},
    {ScheduleKind::interleaved, "bsi", split_interleaved, binary_rounds, binary_final_pieces, false, true},
    {ScheduleKind::interleaved_rows, "bsir", split_interleaved_rows, binary_rounds, binary_final_pieces, false, false},
    {ScheduleKind::radix_k, "radixk", split_tiles, radix_rounds, radix_final_pieces, true, false},
    {ScheduleKind::direct, "direct", split_tiles, direct_rounds, direct_final_pieces, true, false},
}};

namespace detail {

constexpr bool schedule_rows_in_order() {
  for (std::size_t i = 0; i < kScheduleTraits.size(); ++i) {
    const ScheduleTraits& row = kScheduleTraits[i];
    if (static_cast<std::size_t>(row.kind) != i || row.name.empty()) return false;
  }
  return true;
}

}  // namespace detail

static_assert(detail::schedule_rows_in_order(),
              "kScheduleTraits needs one row per ScheduleKind, in enumerator order");
// (Its functions are checked by Schedules.EveryRowHasItsFunctions: comparing a function's address
// with null is not a constant expression in every build, the sanitizers' among them.)

// The properties of `kind` (which must not be ScheduleKind::count).
constexpr const ScheduleTraits& traits(ScheduleKind kind) { return kScheduleTraits[static_cast<std::size_t>(kind)]; }

constexpr std::string_view schedule_name(ScheduleKind kind) { return traits(kind).name; }

}  // namespace sortlast
