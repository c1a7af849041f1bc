#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <numeric>
#include <random>

#include "sortlast/composite/method.hpp"
#include "sortlast/schedule/schedule.hpp"
#include "schedule_oracle.hpp"

namespace sortlast {
namespace {

std::vector<int> identity(int n) {
  std::vector<int> v(static_cast<std::size_t>(n));
  std::iota(v.begin(), v.end(), 0);
  return v;
}

std::vector<int> shuffled(int n) {
  std::vector<int> v = identity(n);
  std::mt19937 rng(static_cast<unsigned>(n));
  std::shuffle(v.begin(), v.end(), rng);
  return v;
}

// Every schedule from the table that defines them, those whose rounds take a Remainder with both.
const std::vector<ScheduleOptions> kAllSchedules = [] {
  std::vector<ScheduleOptions> all;
  for (const ScheduleTraits& s : kScheduleTraits) {
    all.push_back({s.kind, Remainder::telescope, {}});
    if (s.rounds == binary_rounds) all.push_back({s.kind, Remainder::fold, {}});
  }
  return all;
}();

std::string describe(const ScheduleOptions& o, int p) {
  return std::string(schedule_name(o.kind)) + "/" + std::string(remainder_name(o.remainder)) + " P=" + std::to_string(p);
}

// The final pieces of all ranks cover every pixel exactly once.
void expect_partition(const std::vector<Plan>& plans, std::int64_t w, std::int64_t h, const std::string& what) {
  std::vector<int> owner(static_cast<std::size_t>(w * h), -1);
  for (std::size_t r = 0; r < plans.size(); ++r) {
    for_each_span(plans[r].result, plans[r].result.rect, w, [&](const Span& s) {
      for (std::int64_t i = 0; i < s.count; ++i) {
        auto& o = owner[static_cast<std::size_t>(s.start + i * s.step)];
        ASSERT_EQ(o, -1) << what << ": pixel owned twice";
        o = static_cast<int>(r);
      }
    });
  }
  for (int o : owner) ASSERT_NE(o, -1) << what << ": pixel owned by nobody";
}

// Every send of round k has a matching receive of the same region in the peer's round k, and
// the two sides disagree on who is in front.
void expect_matched(const std::vector<Plan>& plans, const std::vector<int>& order, const std::string& what) {
  const std::vector<int> position = positions_of(order, static_cast<int>(order.size()));
  std::size_t rounds = plans[0].rounds.size();
  for (std::size_t r = 0; r < plans.size(); ++r) ASSERT_EQ(plans[r].rounds.size(), rounds) << what;
  for (std::size_t k = 0; k < rounds; ++k) {
    std::map<std::pair<int, int>, Region> sent;
    for (std::size_t r = 0; r < plans.size(); ++r)
      for (const Transfer& t : plans[r].rounds[k].sends) {
        ASSERT_TRUE(sent.emplace(std::pair{static_cast<int>(r), t.peer}, t.region).second) << what << ": two messages";
        EXPECT_EQ(t.peer_in_front, position[t.peer] < position[r]) << what;
      }
    std::size_t received = 0;
    for (std::size_t r = 0; r < plans.size(); ++r)
      for (const Transfer& t : plans[r].rounds[k].receives) {
        const auto it = sent.find({t.peer, static_cast<int>(r)});
        ASSERT_NE(it, sent.end()) << what << ": round " << k << " rank " << r << " waits for " << t.peer;
        EXPECT_EQ(it->second, t.region) << what;
        EXPECT_EQ(t.peer_in_front, position[t.peer] < position[r]) << what;
        ++received;
      }
    EXPECT_EQ(received, sent.size()) << what << ": a message nobody receives";
  }
}

TEST(Schedules, EveryRowHasItsFunctions) {
  for (const ScheduleTraits& row : kScheduleTraits) {
    EXPECT_NE(row.split, nullptr) << row.name;
    EXPECT_NE(row.rounds, nullptr) << row.name;
    EXPECT_NE(row.pieces, nullptr) << row.name;
  }
}

TEST(Schedules, EveryScheduleOnEveryProcessCountPartitionsAndMatches) {
  for (const ScheduleOptions& o : kAllSchedules)
    for (int p : {1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 24, 31, 32})
      for (auto [w, h] : {std::pair<std::int64_t, std::int64_t>{64, 48}, {77, 31}}) {
        const std::vector<int> order = shuffled(p);
        const std::vector<Plan> plans = make_plans(o, w, h, order);
        expect_partition(plans, w, h, describe(o, p));
        expect_matched(plans, order, describe(o, p));
      }
}

TEST(Schedules, PowerOfTwoBinarySwapHasLogPRoundsAndHalvesEachTime) {
  const std::vector<Plan> plans = make_plans({ScheduleKind::halves}, 64, 64, identity(16));
  for (const Plan& plan : plans) {
    ASSERT_EQ(plan.rounds.size(), 4u);
    std::int64_t owned = 64 * 64;
    for (const Round& r : plan.rounds) {
      ASSERT_EQ(r.sends.size(), 1u);
      owned /= 2;
      EXPECT_EQ(pixel_count(r.keep, 64), owned);
    }
  }
}

TEST(Schedules, HalvesSplitTheLongerSide) {
  const Plan plan = make_plans({ScheduleKind::halves}, 768, 384, identity(4))[3];
  EXPECT_EQ(plan.rounds[0].keep.rect, (Rect{384, 0, 768, 384}));
  EXPECT_EQ(plan.rounds[1].keep.rect, (Rect{576, 0, 768, 384}));
}

TEST(Schedules, FoldingHandsTheExtraImagesToANeighbourFirst) {
  const std::vector<Plan> plans = make_plans({ScheduleKind::halves, Remainder::fold, {}}, 32, 32, identity(6));
  // P = 6: positions 1 and 3 fold into 0 and 2 in round 0, then 4 ranks swap in 2 rounds.
  ASSERT_EQ(plans[1].rounds.size(), 3u);
  EXPECT_EQ(plans[1].rounds[0].sends.at(0).peer, 0);
  EXPECT_EQ(plans[1].rounds[0].sends.at(0).region, whole_image(32, 32));
  EXPECT_TRUE(is_empty(plans[1].result));
  EXPECT_EQ(plans[0].rounds[0].receives.at(0).peer, 1);
  EXPECT_FALSE(plans[0].rounds[0].receives.at(0).peer_in_front);
  EXPECT_TRUE(plans[4].rounds[0].receives.empty());
  EXPECT_EQ(pixel_count(plans[5].result, 32), 32 * 32 / 4);
}

TEST(Schedules, TelescopingSendsTheBackGroupsPiecesIntoTheFrontGroup) {
  const std::vector<Plan> plans = make_plans({ScheduleKind::halves, Remainder::telescope, {}}, 32, 32, identity(6));
  // P = 6: ranks 0..3 swap in rounds 0 and 1; ranks 4, 5 swap in round 0 and send in round 2.
  ASSERT_EQ(plans[0].rounds.size(), 3u);
  for (int r = 4; r < 6; ++r) {
    EXPECT_TRUE(plans[r].rounds[1].sends.empty());
    EXPECT_EQ(plans[r].rounds[2].sends.size(), 2u);
    EXPECT_TRUE(is_empty(plans[r].result));
  }
  for (int r = 0; r < 4; ++r) {
    ASSERT_EQ(plans[r].rounds[2].receives.size(), 1u);
    EXPECT_EQ(pixel_count(plans[r].result, 32), 32 * 32 / 4);
  }
}

TEST(Schedules, RadixKRoundsFollowTheFactors) {
  const std::vector<Plan> plans = make_plans({ScheduleKind::radix_k, Remainder::telescope, {4, 3}}, 48, 48, identity(12));
  for (const Plan& plan : plans) {
    ASSERT_EQ(plan.rounds.size(), 2u);
    EXPECT_EQ(plan.rounds[0].sends.size(), 3u);
    EXPECT_EQ(plan.rounds[1].sends.size(), 2u);
    EXPECT_EQ(pixel_count(plan.result, 48), 48 * 48 / 12);
  }
  // Receives: front senders nearest first, then senders behind nearest first.
  const auto& receives = plans[2].rounds[0].receives;
  ASSERT_EQ(receives.size(), 3u);
  EXPECT_EQ(receives[0].peer, 1);
  EXPECT_EQ(receives[1].peer, 0);
  EXPECT_EQ(receives[2].peer, 3);
}

TEST(Schedules, DirectSendIsOneRound) {
  for (const Plan& plan : make_plans({ScheduleKind::direct}, 40, 30, identity(5))) {
    ASSERT_EQ(plan.rounds.size(), 1u);
    EXPECT_EQ(plan.rounds[0].sends.size(), 4u);
    EXPECT_EQ(plan.rounds[0].receives.size(), 4u);
  }
}

TEST(Schedules, DefaultRadix) {
  EXPECT_EQ(default_radix(1), std::vector<int>{});
  EXPECT_EQ(default_radix(64), (std::vector<int>{8, 8}));
  EXPECT_EQ(default_radix(12), (std::vector<int>{6, 2}));
  EXPECT_EQ(default_radix(1000), (std::vector<int>{8, 5, 5, 5}));
  EXPECT_EQ(default_radix(4096), (std::vector<int>{8, 8, 8, 8}));
  EXPECT_EQ(default_radix(26), (std::vector<int>{2, 13}));
}

TEST(Schedules, RefuseWhatCannotRun) {
  EXPECT_THROW(make_plans({ScheduleKind::radix_k, Remainder::telescope, {2, 2}}, 8, 8, identity(6)), std::invalid_argument);
  EXPECT_THROW(make_plans({ScheduleKind::radix_k, Remainder::telescope, {0, 6}}, 8, 8, identity(6)), std::invalid_argument);
  EXPECT_THROW(make_plans({ScheduleKind::halves}, 8, 8, std::vector<int>{0, 0}), std::invalid_argument);
  EXPECT_THROW(make_plans({ScheduleKind::halves}, 8, 8, std::vector<int>{0, 2}), std::invalid_argument);
  try {
    make_plans({ScheduleKind::radix_k, Remainder::telescope, {2, 2}}, 8, 8, identity(6));
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "radix 2,2 multiplies to 4, not to the 6 ranks");
  }
  EXPECT_THROW(parse_remainder("squash"), std::invalid_argument);
}

// Parts by content: with every rank's bounding rectangle given, radix-k and direct-send still
// partition the image and match every send with a receive, and each rank's own plan is its entry
// in the full set, on every process count and order.
TEST(Schedules, PartsByContentStillPartitionAndMatch) {
  std::mt19937 rng(7);
  for (const ScheduleKind kind : {ScheduleKind::radix_k, ScheduleKind::direct})
    for (int p : {2, 3, 4, 6, 8, 12, 16, 27, 32, 64})
      for (auto [w, h] : {std::pair<std::int64_t, std::int64_t>{64, 48}, {77, 31}}) {
        ScheduleOptions o{kind};
        for (int r = 0; r < p; ++r) {
          std::uniform_int_distribution<std::int64_t> x(0, w - 1), y(0, h - 1);
          const std::int64_t x0 = x(rng), y0 = y(rng);
          o.content.push_back(r % 5 == 4 ? Rect{} : Rect{x0, y0, std::min(w, x0 + 1 + x(rng) / 2), std::min(h, y0 + 1 + y(rng) / 2)});
        }
        const std::vector<int> order = shuffled(p);
        const std::vector<Plan> plans = make_plans(o, w, h, order);
        const std::string what = describe(o, p) + " by content";
        expect_partition(plans, w, h, what);
        expect_matched(plans, order, what);
        const std::vector<Region> results = final_regions(o, w, h, order);
        for (int r = 0; r < p; ++r) ASSERT_EQ(results[static_cast<std::size_t>(r)], plans[static_cast<std::size_t>(r)].result) << what;
      }
}

// Each rank keeps the part its own pixels lie in: two ranks whose pixels lie in the half the
// fixed choice gives the other swap halves (the CT head at P = 2 looks like this), and four ranks
// each in one quadrant keep their own quadrants in one round of direct-send or radix-4. Blank
// images (every rectangle empty) plan as the fixed choice.
TEST(Schedules, PartsByContentKeepWhatEachRankCovers) {
  ScheduleOptions two{ScheduleKind::radix_k};
  two.content = {Rect{60, 10, 90, 50}, Rect{5, 0, 40, 60}};  // rank 0 on the right, rank 1 on the left
  const std::vector<Plan> fixed = make_plans({ScheduleKind::radix_k}, 100, 60, identity(2));
  const std::vector<Plan> moved = make_plans(two, 100, 60, identity(2));
  EXPECT_EQ(fixed[0].result.rect, (Rect{0, 0, 50, 60}));
  EXPECT_EQ(moved[0].result.rect, (Rect{50, 0, 100, 60}));
  EXPECT_EQ(moved[1].result.rect, (Rect{0, 0, 50, 60}));
  EXPECT_TRUE(moved[0].rounds[0].receives.at(0).peer_in_front == fixed[0].rounds[0].receives.at(0).peer_in_front);

  const Rect quadrant[4] = {{0, 0, 50, 30}, {50, 0, 100, 30}, {0, 30, 50, 60}, {50, 30, 100, 60}};
  const std::vector<int> order{2, 0, 3, 1};
  for (const ScheduleKind kind : {ScheduleKind::direct, ScheduleKind::radix_k}) {
    ScheduleOptions four{kind};
    for (int r = 0; r < 4; ++r) {  // rank r draws inside quadrant 3 - r, a margin away from its sides
      const Rect& q = quadrant[3 - r];
      four.content.push_back(Rect{q.x0 + 2, q.y0 + 2, q.x1 - 2, q.y1 - 2});
    }
    const std::vector<Plan> plans = make_plans(four, 100, 60, order);
    for (int r = 0; r < 4; ++r) EXPECT_EQ(plans[static_cast<std::size_t>(r)].result.rect, quadrant[3 - r]) << schedule_name(kind) << " rank " << r;
    ScheduleOptions blank{kind};
    blank.content.assign(4, Rect{});
    EXPECT_EQ(make_plans(blank, 100, 60, order), make_plans(ScheduleOptions{kind}, 100, 60, order));
  }
}

TEST(Schedules, PartsByContentRefuseWhatCannotRun) {
  ScheduleOptions halves{ScheduleKind::halves};
  halves.content.assign(2, Rect{});
  try {
    make_plan(halves, 8, 8, identity(2), 0);
    ADD_FAILURE() << "parts by content taken for bs";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "parts by content need the radixk or direct schedule, not bs");
  }
  ScheduleOptions short_list{ScheduleKind::radix_k};
  short_list.content.assign(3, Rect{});
  try {
    final_regions(short_list, 8, 8, identity(4));
    ADD_FAILURE() << "three rectangles taken for four ranks";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "parts by content got 3 rectangles for 4 ranks");
  }
}

TEST(RegionIntersect, ChineseRemainder) {
  const Region a{{0, 0, 10, 10}, 1, 2}, b{{0, 0, 10, 10}, 3, 4}, c{{0, 0, 10, 10}, 0, 4};
  EXPECT_EQ(intersect(a, b), (Region{{0, 0, 10, 10}, 3, 4}));
  EXPECT_TRUE(is_empty(intersect(a, c)));
  const Region d{{0, 0, 10, 10}, 2, 3};
  EXPECT_EQ(intersect(a, d), (Region{{0, 0, 10, 10}, 5, 6}));
  EXPECT_EQ(intersect(Region{{0, 0, 5, 5}, 0, 1}, Region{{3, 3, 8, 8}, 0, 1}), (Region{{3, 3, 5, 5}, 0, 1}));
  // Regions of rows: the same arithmetic on the row index; a plain rectangle keeps the other's rows.
  const Region ra{{0, 0, 10, 10}, 1, 2, true}, rb{{0, 0, 10, 10}, 3, 4, true};
  EXPECT_EQ(intersect(ra, rb), (Region{{0, 0, 10, 10}, 3, 4, true}));
  EXPECT_TRUE(is_empty(intersect(ra, Region{{0, 0, 10, 10}, 0, 4, true})));
  EXPECT_EQ(intersect(Region{{2, 2, 6, 6}, 0, 1}, rb), (Region{{2, 2, 6, 6}, 3, 4, true}));
  EXPECT_EQ(intersect(rb, Region{{2, 2, 6, 6}, 0, 1}), (Region{{2, 2, 6, 6}, 3, 4, true}));
  EXPECT_THROW(intersect(a, ra), std::logic_error);
}

// Each rank's own plan, computed alone, is its entry in the full set; final_regions is every
// entry's result. Every schedule x remainder, P = 1..64, three orders, even and odd sizes.
TEST(Schedules, EachRanksOwnPlanEqualsItsEntryInTheFullSet) {
  const std::pair<std::int64_t, std::int64_t> sizes[] = {{40, 30}, {77, 31}, {5, 3}};
  for (const ScheduleOptions& o : kAllSchedules)
    for (int p = 1; p <= 64; ++p) {
      std::vector<int> reversed = identity(p);
      std::reverse(reversed.begin(), reversed.end());
      for (const std::vector<int>& order : {identity(p), reversed, shuffled(p)})
        for (const auto& [w, h] : sizes) {
          const std::vector<Plan> all = testing::oracle_plans(o, w, h, order);
          const std::vector<Region> results = final_regions(o, w, h, order);
          ASSERT_EQ(results.size(), all.size());
          for (int r = 0; r < p; ++r) {
            ASSERT_EQ(make_plan(o, w, h, order, r), all[static_cast<std::size_t>(r)])
                << describe(o, p) << " rank " << r << " " << w << "x" << h;
            ASSERT_EQ(results[static_cast<std::size_t>(r)], all[static_cast<std::size_t>(r)].result) << describe(o, p);
          }
        }
    }
  // Radix-k with an explicit radix, ones included.
  for (const std::vector<int>& radix : {std::vector<int>{3, 4}, std::vector<int>{2, 1, 6}, std::vector<int>{12}}) {
    const ScheduleOptions o{ScheduleKind::radix_k, Remainder::telescope, radix};
    const std::vector<int> order = shuffled(12);
    const std::vector<Plan> all = testing::oracle_plans(o, 50, 21, order);
    for (int r = 0; r < 12; ++r) EXPECT_EQ(make_plan(o, 50, 21, order, r), all[static_cast<std::size_t>(r)]);
    EXPECT_EQ(make_plans(o, 50, 21, order), all);
  }
  EXPECT_THROW(make_plan(kAllSchedules[0], 8, 8, identity(4), 4), std::invalid_argument);
  EXPECT_THROW(make_plan({ScheduleKind::radix_k, Remainder::telescope, {3}}, 8, 8, identity(4), 0),
               std::invalid_argument);
}

TEST(Methods, NamesAndAliases) {
  EXPECT_EQ(parse_method("bs"), parse_method("bs-full"));
  EXPECT_EQ(parse_method("bsbr"), parse_method("bs-br"));
  EXPECT_EQ(parse_method("bslc"), parse_method("bsir-rle"));
  EXPECT_EQ(parse_method("bsbrc"), parse_method("bs-brc"));
  EXPECT_EQ(parse_method("radixk"), parse_method("radixk-full"));
  for (const std::string& name : all_method_names()) EXPECT_EQ(method_name(parse_method(name)), name);
  EXPECT_EQ(all_method_names().size(), 1u + 5u * 5u);
  EXPECT_THROW(parse_method("bsx"), std::invalid_argument);
  EXPECT_THROW(parse_method("radixk-zip"), std::invalid_argument);
  EXPECT_EQ(parse_wire_format("half"), WireFormat::half);
  EXPECT_THROW(parse_wire_format("png"), std::invalid_argument);
}

// all_method_names and the parser come from the kind tables: every schedule x encoding pair is
// listed once, and the parser's error names every kind.
TEST(Methods, EveryScheduleAndEncodingFromTheTables) {
  const std::vector<std::string> names = all_method_names();
  EXPECT_EQ(names.size(), 1u + kScheduleKindCount * kEncodingKindCount);
  for (const ScheduleTraits& s : kScheduleTraits)
    for (const EncodingTraits& e : kEncodingTraits) {
      const Method m{false, s.kind, e.kind};
      EXPECT_EQ(std::count(names.begin(), names.end(), method_name(m)), 1) << method_name(m);
      EXPECT_EQ(parse_method(std::string(s.name) + "-" + std::string(e.name)), m);
    }
  try {
    parse_method("nope");
    ADD_FAILURE() << "parse_method accepted 'nope'";
  } catch (const std::invalid_argument& error) {
    const std::string what = error.what();
    for (const ScheduleTraits& s : kScheduleTraits) EXPECT_NE(what.find(std::string(s.name)), std::string::npos);
    for (const EncodingTraits& e : kEncodingTraits) EXPECT_NE(what.find(std::string(e.name)), std::string::npos);
  }
  for (const WireFormatTraits& w : kWireFormatTraits) EXPECT_EQ(parse_wire_format(w.name), w.format);
  EXPECT_TRUE(uses_rect(EncodingKind::adaptive));
  EXPECT_FALSE(uses_rect(EncodingKind::run_length));
  EXPECT_TRUE(writes_blank(EncodingKind::rect));
  EXPECT_FALSE(writes_blank(EncodingKind::rect_run_length));
}

}  // namespace
}  // namespace sortlast
