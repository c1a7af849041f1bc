// Shared by the render tests: serial compositing of brick subimages and image comparison.
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

#include "sortlast/image/image.hpp"
#include "sortlast/partition/brick.hpp"
#include "sortlast/render/raycast.hpp"

namespace sortlast::test {

// "over" of the images front to back in `order`.
inline Image<RGBA32> composite_in_order(const std::vector<Image<RGBA32>>& images, const std::vector<int>& order) {
  Image<RGBA32> out(images.at(0).width(), images.at(0).height());
  for (int i : order) {
    const Image<RGBA32>& img = images.at(static_cast<std::size_t>(i));
    for (std::int64_t p = 0; p < out.pixel_count(); ++p) out.data()[p] = over(out.data()[p], img.data()[p]);
  }
  return out;
}

// The largest difference of any channel of any pixel.
template <class P>
double max_difference(const Image<P>& a, const Image<P>& b) {
  if (a.width() != b.width() || a.height() != b.height()) return 1e9;
  double d = 0;
  for (std::int64_t p = 0; p < a.pixel_count(); ++p)
    for (int c = 0; c < P::channels; ++c)
      d = std::max(d, std::fabs(static_cast<double>(a.data()[p].c[c]) - static_cast<double>(b.data()[p].c[c])));
  return d;
}

// Renders `volume` split into `count` k-d bricks, one subimage each, composited in the
// visibility order for `camera` (or in the reverse of it).
inline Image<RGBA32> render_in_bricks(const Volume& volume, int count, const TransferFunction& tf, const Camera& camera,
                                      bool reverse = false, const RenderOptions& options = {}) {
  const KdTree tree = KdTree::build(volume.dims, count, volume.spacing);
  std::vector<Image<RGBA32>> images;
  for (int b = 0; b < count; ++b)
    images.push_back(render_brick(extract_brick(volume, tree.brick(b)), volume_info(volume), tf, camera, options));
  std::vector<int> order = visibility_order(tree, camera, VolumeFrame{volume.dims, volume.spacing});
  if (reverse) std::reverse(order.begin(), order.end());
  return composite_in_order(images, order);
}

}  // namespace sortlast::test
