// The frame loop's settings (pipeline/frame_loop.hpp) of the public RenderSettings: the one
// translation, shared by the Renderer (renderer_api.cpp) and `sortlast render`.
#pragma once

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
  return fs;
}

}  // namespace sortlast::api
