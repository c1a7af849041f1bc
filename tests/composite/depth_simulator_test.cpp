// Depth compositing for process counts beyond the MPI tests' (virtual ranks in the simulator):
// every method and remainder strategy gives exactly the nearest-wins reference at P that are
// powers of two and P that are not.
#include <gtest/gtest.h>

#include <numeric>

#include "depth_images.hpp"
#include "sortlast/composite/simulator.hpp"

namespace sortlast {
namespace {

using sortlast::testing::depth_reference;
using sortlast::testing::random_depth_image;

TEST(DepthSimulator, EveryMethodMatchesTheReferenceAtManyRankCounts) {
  for (int p : {11, 16, 24, 37}) {
    std::vector<Image<RGBAZ32>> images;
    for (int r = 0; r < p; ++r) images.push_back(random_depth_image(47, 38, 900u + static_cast<std::uint32_t>(r)));
    std::vector<int> order(static_cast<std::size_t>(p));
    std::iota(order.begin(), order.end(), 0);
    const Image<RGBAZ32> want = depth_reference(images, order);
    for (const std::string& name : all_method_names()) {
      for (Remainder remainder : {Remainder::telescope, Remainder::fold}) {
        const Method m = parse_method(name);
        if (remainder == Remainder::fold && traits(m.schedule).rounds != binary_rounds) continue;
        CompositeOptions options{m, {}, remainder};
        options.op = Operator::depth;
        const SimulationResult<RGBAZ32> got = simulate(images, options);
        std::int64_t differing = 0;
        for (std::int64_t i = 0; i < want.pixel_count(); ++i) differing += !(got.image.data()[i] == want.data()[i]);
        EXPECT_EQ(differing, 0) << name << "/" << remainder_name(remainder) << " P=" << p;
      }
    }
  }
}

}  // namespace
}  // namespace sortlast
