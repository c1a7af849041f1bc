#include <gtest/gtest.h>

#include <numeric>
#include <set>

#include "sortlast/composite/method.hpp"
#include "sortlast/schedule/schedule.hpp"

namespace sortlast {
namespace {

std::vector<int> identity(int n) {
  std::vector<int> v(static_cast<std::size_t>(n));
  std::iota(v.begin(), v.end(), 0);
  return v;
}

// The final pieces of all ranks cover every pixel exactly once.
void expect_partition(ScheduleKind schedule, std::int64_t w, std::int64_t h, const std::vector<int>& order) {
  std::vector<int> owner(static_cast<std::size_t>(w * h), -1);
  for (int r = 0; r < static_cast<int>(order.size()); ++r) {
    const Plan plan = make_plan(schedule, w, h, order, r);
    for_each_span(plan.result, plan.result.rect, w, [&](const Span& s) {
      for (std::int64_t i = 0; i < s.count; ++i) {
        auto& o = owner[static_cast<std::size_t>(s.start + i * s.step)];
        EXPECT_EQ(o, -1);
        o = r;
      }
    });
  }
  for (int o : owner) ASSERT_NE(o, -1);
}

TEST(Schedules, FinalPiecesPartitionTheImage) {
  for (ScheduleKind s : {ScheduleKind::halves, ScheduleKind::interleaved})
    for (int p : {1, 2, 4, 8, 16, 32})
      for (auto [w, h] : {std::pair<std::int64_t, std::int64_t>{64, 64}, {769, 383}, {5, 3}}) {
        std::vector<int> order = identity(p);
        std::reverse(order.begin(), order.end());
        expect_partition(s, w, h, order);
      }
}

TEST(Schedules, PartnersAgreeOnWhatTheyExchange) {
  const std::vector<int> order{5, 2, 7, 0, 3, 6, 1, 4};
  for (ScheduleKind s : {ScheduleKind::halves, ScheduleKind::interleaved})
    for (int r = 0; r < 8; ++r) {
      const Plan mine = make_plan(s, 96, 64, order, r);
      ASSERT_EQ(mine.rounds.size(), 3u);
      for (std::size_t k = 0; k < 3; ++k) {
        const Transfer& send = mine.rounds[k].sends.at(0);
        const Plan theirs = make_plan(s, 96, 64, order, send.peer);
        const Transfer& recv = theirs.rounds[k].receives.at(0);
        EXPECT_EQ(recv.peer, r);
        EXPECT_EQ(recv.region, send.region);
        EXPECT_NE(recv.peer_in_front, send.peer_in_front);
        EXPECT_EQ(mine.rounds[k].receives.at(0).region, mine.rounds[k].keep);
      }
    }
}

TEST(Schedules, HalvesSplitTheLongerSide) {
  const Plan plan = make_plan(ScheduleKind::halves, 768, 384, identity(4), 3);
  EXPECT_EQ(plan.rounds[0].keep.rect, (Rect{384, 0, 768, 384}));
  EXPECT_EQ(plan.rounds[1].keep.rect, (Rect{576, 0, 768, 384}));
}

TEST(Schedules, RefuseNonPowersOfTwoAndBadOrders) {
  EXPECT_THROW(make_plan(ScheduleKind::halves, 8, 8, identity(3), 0), std::invalid_argument);
  EXPECT_THROW(make_plan(ScheduleKind::interleaved, 8, 8, identity(6), 0), std::invalid_argument);
  EXPECT_THROW(make_plan(ScheduleKind::halves, 8, 8, std::vector<int>{0, 0}, 0), std::invalid_argument);
  EXPECT_THROW(make_plan(ScheduleKind::halves, 8, 8, std::vector<int>{0, 2}, 0), std::invalid_argument);
  try {
    check_process_count(ScheduleKind::halves, 6);
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "schedule 'bs' needs a power-of-two number of ranks, got 6");
  }
}

TEST(Methods, NamesAndAliases) {
  EXPECT_EQ(parse_method("bs"), parse_method("bs-full"));
  EXPECT_EQ(parse_method("bsbr"), parse_method("bs-br"));
  EXPECT_EQ(parse_method("bslc"), parse_method("bsi-rle"));
  EXPECT_EQ(parse_method("bsbrc"), parse_method("bs-brc"));
  for (const char* name : {"serial", "bs", "bsbr", "bslc", "bsbrc", "bs-rle", "bsi-full", "bsi-br", "bsi-brc"})
    EXPECT_EQ(method_name(parse_method(name)), name);
  EXPECT_THROW(parse_method("bsx"), std::invalid_argument);
}

}  // namespace
}  // namespace sortlast
