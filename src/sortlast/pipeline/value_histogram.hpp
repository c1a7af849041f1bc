// The histogram of a volume's values, as a reduction over the ranks' bricks: each rank counts
// the voxels its brick counts (every voxel of the volume by exactly one rank), then one sum.
#pragma once

#include <cstdint>
#include <vector>

#include "sortlast/comm/communicator.hpp"
#include "sortlast/pipeline/scene_bricks.hpp"

namespace sortlast {

// The finite voxels of the volume counted in `bins` equal bins over [info().min_value,
// info().max_value] (a volume of one value puts them all in bin 0); NaN and infinite voxels are
// not counted. Collective over `comm`, every rank passing the same `bins`, each getting the
// whole histogram. Throws std::invalid_argument for bins outside 1..65536.
std::vector<std::int64_t> value_histogram(Communicator& comm, const SceneBricks& bricks, int bins);

}  // namespace sortlast
