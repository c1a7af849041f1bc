// Ray casting of one brick into a full-size subimage of premultiplied RGBA32 pixels.
//
// Every ray samples one global lattice, t_k = t0 + k * dt, where t0 is where the ray enters the
// whole volume's domain (independent of the brick), and a sample is taken by the one brick
// whose half-open box [lo, hi) holds its position. Compositing the bricks' subimages with
// "over" front to back therefore gives the image of the whole volume for any number of bricks
// (up to rounding and early ray termination at `termination` opacity).
#pragma once

#include <cstdint>

#include "sortlast/image/image.hpp"
#include "sortlast/partition/brick.hpp"
#include "sortlast/render/camera.hpp"
#include "sortlast/render/transfer_function.hpp"

namespace sortlast {

struct RenderOptions {
  double step = 0.5;             // sample distance, as a fraction of the smallest voxel spacing
  float termination = 0.999f;    // a ray stops once its opacity in this brick reaches this
  int table_entries = 4096;      // transfer function lookup table size over [min, max]
  bool skip_empty_space = true;  // skip blocks of 8^3 cells that are wholly transparent (the
                                 // image is the same either way, only faster)
};

struct RenderStats {
  std::int64_t rays = 0;      // rays cast (pixels inside the brick's projected rectangle)
  std::int64_t samples = 0;   // samples taken inside the brick
  Rect rect;                  // the pixels rays were cast for
  double seconds = 0;
};

// Renders `brick` of the volume described by `info` through `tf` as seen by `camera`, into an
// image of camera.width x camera.height; pixels no sample of this brick reaches stay blank.
// Throws std::invalid_argument for a step or table size that is not positive.
Image<RGBA32> render_brick(const Brick& brick, const VolumeInfo& info, const TransferFunction& tf,
                           const Camera& camera, const RenderOptions& options = {},
                           RenderStats* stats = nullptr);

// Renders the whole of `volume` as one brick (the P = 1 reference).
Image<RGBA32> render_volume(const Volume& volume, const TransferFunction& tf, const Camera& camera,
                            const RenderOptions& options = {}, RenderStats* stats = nullptr);

// The bricks' visibility order (front to back) for `camera` on a volume of `frame`.
std::vector<int> visibility_order(const KdTree& tree, const Camera& camera, const VolumeFrame& frame);

}  // namespace sortlast
