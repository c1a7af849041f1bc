// The frame loop as a library: this rank's brick (SceneBricks) -> BrickRenderer -> Compositor,
// frame after frame, with one renderer and one compositor for all of them. `sortlast render`,
// the C and C++ Renderer and Python's sortlast.Renderer are shells over it; what they do with
// the composited frame (files, the caller's buffer) is theirs.
#pragma once

#include <optional>
#include <span>
#include <type_traits>
#include <vector>

#include "sortlast/comm/communicator.hpp"
#include "sortlast/composite/compositor.hpp"
#include "sortlast/pipeline/scene_bricks.hpp"
#include "sortlast/render/camera.hpp"
#include "sortlast/render/pixel_convert.hpp"
#include "sortlast/render/raycast.hpp"
#include "sortlast/render/transfer_function.hpp"

namespace sortlast {

// What is decided once for all frames of a loop.
struct FrameSettings {
  std::int64_t width = 768, height = 768;
  CompositeOptions compositing;
  RenderOptions rendering;
};

// This rank's part of one frame before compositing.
struct Subimage {
  ViewSpec view;
  Camera camera;
  Image<RGBA32> image;     // full size, premultiplied; empty once handed to the compositor
  std::vector<int> order;  // the ranks front to back
  RenderStats stats;       // the first frame after prepare() includes the preparation
};

// One compositor for every frame: composite() converts the subimage to P (in a buffer kept
// across frames) unless P is RGBA32, and returns what the compositor left on this rank.
template <class P>
class FrameCompositor {
 public:
  FrameCompositor(Communicator& comm, std::int64_t width, std::int64_t height, const CompositeOptions& options)
      : compositor_(comm, width, height, options) {}
  const CompositeFrame<P>& composite(const Image<RGBA32>& rendered, std::span<const int> order, FrameTarget target = {}) {
    const auto count = static_cast<std::size_t>(rendered.pixel_count());
    if constexpr (std::is_same_v<P, RGBA32>) {
      return compositor_.composite(std::span<const P>(rendered.data(), count), order, target);
    } else {
      if (converted_.width() != rendered.width() || converted_.height() != rendered.height())
        converted_ = Image<P>(rendered.width(), rendered.height());
      P* out = converted_.data();
      for (std::size_t i = 0; i < count; ++i) out[i] = convert_pixel<P>(rendered.data()[i]);
      return compositor_.composite(std::span<const P>(out, count), order, target);
    }
  }
  // The same, handing `rendered` over as the compositor's working image when it needs no
  // conversion (no copy; `rendered` is left empty).
  const CompositeFrame<P>& composite_adopting(Image<RGBA32>&& rendered, std::span<const int> order,
                                              FrameTarget target = {}) {
    if constexpr (std::is_same_v<P, RGBA32>) return compositor_.composite(std::move(rendered), order, target);
    else return composite(rendered, order, target);
  }

 private:
  Compositor<P> compositor_;
  Image<P> converted_;
};

// A frame loop over `bricks` (which must outlive it), collective over `comm`: every rank makes
// it alike and calls render() and composite() alike.
template <class P>
class FrameLoop {
 public:
  // Builds the renderer's tables for `tf` and the compositor. Throws std::invalid_argument for
  // render or compositing options out of range (alike on every rank).
  FrameLoop(Communicator& comm, const SceneBricks& bricks, const TransferFunction& tf, const FrameSettings& settings)
      : bricks_(&bricks), settings_(settings),
        compositor_(comm, settings.width, settings.height, settings.compositing) {
    prepare(tf);
  }

  // Rebuilds the renderer's tables and empty-space blocks, after the bricks' voxels (reload) or
  // the transfer function changed. Not collective.
  void prepare(const TransferFunction& tf) {
    tf_ = tf;
    renderer_.reset();
    renderer_.emplace(bricks_->brick(), bricks_->info(), tf_, settings_.rendering);
    prepared_ = true;
  }

  // Renders this rank's brick for `view` into subimage(), with the ranks' visibility order. Not
  // collective; throws std::invalid_argument (alike on every rank) for a view the camera or
  // the bricks' order refuses.
  Subimage& render(const ViewSpec& view) {
    Subimage& s = subimage_;
    s.view = view;
    s.camera = make_camera(view, bricks_->frame(), settings_.width, settings_.height);
    s.order = bricks_->order(s.camera);
    s.image = renderer_->render(s.camera, &s.stats);
    if (prepared_) {
      s.stats.prepare_seconds = renderer_->prepare_seconds();
      s.stats.seconds += s.stats.prepare_seconds;
      s.stats.cpu_seconds += renderer_->prepare_cpu_seconds();
      prepared_ = false;
    }
    return s;
  }

  // Composites the subimage of the last render(), collectively; `adopt` hands it over as the
  // compositor's working image (no copy; it is then gone).
  const CompositeFrame<P>& composite(FrameTarget target = {}, bool adopt = true) {
    if (adopt) return compositor_.composite_adopting(std::move(subimage_.image), subimage_.order, target);
    return compositor_.composite(subimage_.image, subimage_.order, target);
  }

  Subimage& subimage() { return subimage_; }
  const SceneBricks& bricks() const { return *bricks_; }
  const FrameSettings& settings() const { return settings_; }

 private:
  const SceneBricks* bricks_;
  FrameSettings settings_;
  TransferFunction tf_;
  FrameCompositor<P> compositor_;
  std::optional<BrickRenderer> renderer_;
  bool prepared_ = false;
  Subimage subimage_;
};

}  // namespace sortlast
