// Volumes made in code, with values in [0, 1].
#pragma once

#include "sortlast/volume/volume.hpp"

namespace sortlast {

// The paper's sparse "Cube" case: a hollow cube frame, its twelve edges bars `thickness` voxels
// thick (value 1) on an empty (0) background, inset by a margin of dims/8 from each face.
// Default 256x256x110.
Volume make_cube_frame(const Dims3& dims = {256, 256, 110}, std::int64_t thickness = 4);

// A solid ball of radius 0.4 * the smallest side, value 1 inside falling to 0 over ~2 voxels.
Volume make_sphere(const Dims3& dims = {128, 128, 128});

// The Marschner-Lobb test signal (f_M = 6, alpha = 0.25) sampled on [-1, 1]^3, in [0, 1].
Volume make_marschner_lobb(const Dims3& dims = {41, 41, 41});

// A volume of one constant value (for tests).
Volume make_constant(const Dims3& dims, float value);

}  // namespace sortlast
