#include "sortlast/pipeline/value_histogram.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace sortlast {

std::vector<std::int64_t> value_histogram(Communicator& comm, const SceneBricks& bricks, int bins) {
  if (bins < 1 || bins > 65536)
    throw std::invalid_argument("a histogram needs 1..65536 bins, not " + std::to_string(bins));
  std::vector<std::int64_t> counts(static_cast<std::size_t>(bins), 0);
  const Brick& b = bricks.brick();
  const Box3 box = bricks.counted();
  const double lo = bricks.info().min_value, hi = bricks.info().max_value;
  const double scale = hi > lo ? static_cast<double>(bins) / (hi - lo) : 0;
  if (!box.empty()) {
    for (std::int64_t z = box.lo[2]; z < box.hi[2]; ++z)
      for (std::int64_t y = box.lo[1]; y < box.hi[1]; ++y) {
        const std::int64_t row = ((z - b.origin[2]) * b.dims[1] + (y - b.origin[1])) * b.dims[0] - b.origin[0];
        for (std::int64_t x = box.lo[0]; x < box.hi[0]; ++x) {
          const double v = b.voxels.value(row + x);
          if (!std::isfinite(v)) continue;
          const double at = std::floor((v - lo) * scale);
          ++counts[static_cast<std::size_t>(std::clamp(at, 0.0, static_cast<double>(bins - 1)))];
        }
      }
  }
  comm.reduce_all(counts, Communicator::Reduction::sum);
  return counts;
}

}  // namespace sortlast
