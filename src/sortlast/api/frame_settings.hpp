// The frame loop's settings (pipeline/frame_loop.hpp) of the public RenderSettings: the one
// translation, shared by the Renderer (renderer_api.cpp) and `sortlast render`.
#pragma once

#include <array>
#include <vector>

#include "sortlast/api/translating.hpp"
#include "sortlast/pipeline/frame_loop.hpp"
#include "sortlast/render.hpp"
#include "sortlast/render/threads.hpp"

namespace sortlast::api {

// The frame loop's settings of `s`, whose values each passed their row's check: the compositing
// options parsed (throwing Error for a radix without a radixk method), the rendering options,
// and the threads (0: the rank's share of its node).
inline FrameSettings frame_settings_of(const RenderSettings& s) {
  FrameSettings fs;
  fs.width = s.width;
  fs.height = s.height;
  fs.compositing = compositing_options(options_of(s));
  fs.skip_empty_ranks = s.skip_empty_ranks;
  fs.rendering.step = s.step;
  fs.rendering.termination = static_cast<float>(s.termination);
  fs.rendering.renderer = parse_renderer(s.renderer);
  fs.rendering.voxel_records = !s.compact_memory;
  fs.rendering.threads = s.threads > 0 ? s.threads : default_render_threads(ranks_on_this_node());
  for (std::size_t i = 0; i + 1 < s.gradient_opacity.size(); i += 2)
    fs.rendering.gradient_opacity.push_back({s.gradient_opacity[i], s.gradient_opacity[i + 1]});
  if (s.range.size() == 2) fs.rendering.value_range = std::array<double, 2>{s.range[0], s.range[1]};
  return fs;
}

// The clip box and planes of `s`, given in the data's coordinates (origin + voxel * spacing, the
// bounds the statistics report), as planes n.v <= d in voxel coordinates of `info`'s volume.
inline std::vector<std::array<double, 4>> voxel_clip_planes(const RenderSettings& s, const VolumeInfo& info) {
  std::vector<std::array<double, 4>> planes;
  // n.(origin + v * spacing) <= d  is  (n * spacing).v <= d - n.origin.
  const auto add = [&](double nx, double ny, double nz, double d) {
    planes.push_back({nx * info.spacing[0], ny * info.spacing[1], nz * info.spacing[2],
                      d - (nx * info.origin[0] + ny * info.origin[1] + nz * info.origin[2])});
  };
  if (s.clip_box.size() == 6)
    for (std::size_t a = 0; a < 3; ++a) {
      double n[3] = {0, 0, 0};
      n[a] = -1;  // -x <= -x0
      add(n[0], n[1], n[2], -s.clip_box[2 * a]);
      n[a] = 1;   // x <= x1
      add(n[0], n[1], n[2], s.clip_box[2 * a + 1]);
    }
  for (std::size_t i = 0; i + 3 < s.clip_planes.size(); i += 4)
    add(s.clip_planes[i], s.clip_planes[i + 1], s.clip_planes[i + 2], s.clip_planes[i + 3]);
  return planes;
}

// The frame loop's settings of `s` for the volume `info` describes: as above, with the clip box
// and planes in its voxel coordinates.
inline FrameSettings frame_settings_of(const RenderSettings& s, const VolumeInfo& info) {
  FrameSettings fs = frame_settings_of(s);
  fs.rendering.clip_planes = voxel_clip_planes(s, info);
  return fs;
}

}  // namespace sortlast::api
