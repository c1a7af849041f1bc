// Volumes made in code, with values in [0, 1].
#pragma once

#include <string>
#include <vector>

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

// A synthetic volume by kind and size, whole or one box of it at a time.
enum class SyntheticKind { cube, sphere, marschner_lobb };
struct SyntheticSpec {
  SyntheticKind kind = SyntheticKind::sphere;
  Dims3 dims{128, 128, 128};
  std::int64_t thickness = 4;  // cube: the bars' thickness
};

// "cube:256x256x110" and so on: the volume's source name.
std::string synthetic_source(const SyntheticSpec& spec);

// The voxels of the box [lo, lo + size) of the volume `spec` describes, x fastest: the same
// values, bit for bit, as the whole volume has there. Assumes the box lies inside the volume.
std::vector<float> synthetic_box(const SyntheticSpec& spec, const Dims3& lo, const Dims3& size);

// The whole volume `spec` describes (validated; throws std::runtime_error for bad dimensions).
Volume make_synthetic(const SyntheticSpec& spec);

// A volume of one constant value (for tests).
Volume make_constant(const Dims3& dims, float value);

}  // namespace sortlast
