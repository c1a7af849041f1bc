// The page's transfer points and the renderer's transfer functions agree at every point.
#include <gtest/gtest.h>

#include "sortlast/view/transfer_points.hpp"

namespace sortlast::view {
namespace {

TEST(TransferPoints, AgreeWithTheRenderersCurvesBothWays) {
  for (const auto& preset : page_presets(-1000, 3000)) {
    SCOPED_TRACE(preset.name);
    ASSERT_FALSE(preset.points.empty());
    const TransferFunction tf = parse_transfer_function(transfer_function_text(preset.name), preset.name);
    const TransferFunction back = with_transfer_points(tf, preset.points);
    EXPECT_FALSE(back.normalized);
    EXPECT_EQ(back.shading.enabled, tf.shading.enabled);
    for (std::size_t i = 0; i < preset.points.size(); ++i) {
      if (i > 0) {
        EXPECT_GT(preset.points[i].value, preset.points[i - 1].value);
      }
      const double v = preset.points[i].value;
      const auto a = tf.evaluate(v, -1000, 3000), b = back.evaluate(v, -1000, 3000);
      for (int k = 0; k < 4; ++k) EXPECT_NEAR(a[static_cast<std::size_t>(k)], b[static_cast<std::size_t>(k)], 1e-12) << v;
    }
  }
}

TEST(TransferPoints, NormalizedCurvesLandInTheVolumesUnits) {
  TransferFunction tf;
  tf.normalized = true;
  tf.opacity = {{0, 0}, {1, 0.5}};
  const auto points = transfer_points(tf, 100, 300);
  ASSERT_EQ(points.size(), 2u);
  EXPECT_EQ(points[0].value, 100);
  EXPECT_EQ(points[1].value, 300);
  EXPECT_EQ(points[1].opacity, 0.5);
  EXPECT_EQ(points[1].r, 1);  // white without a colour curve
}

}  // namespace
}  // namespace sortlast::view
