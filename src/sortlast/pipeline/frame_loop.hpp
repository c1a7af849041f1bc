// The frame loop as a library: this rank's brick (SceneBricks) -> BrickRenderer -> Compositor,
// frame after frame, with one renderer and one compositor for all of them. `sortlast render`,
// the C and C++ Renderer and Python's sortlast.Renderer are shells over it; what they do with
// the composited frame (files, the caller's buffer) is theirs.
#pragma once

#include <algorithm>
#include <exception>
#include <memory>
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

// What is decided for the frames of a loop (once, or again by reshape() and set_threads()).
struct FrameSettings {
  std::int64_t width = 768, height = 768;
  CompositeOptions compositing;
  RenderOptions rendering;
  // Ranks whose subimage of a frame is blank (no sample with any opacity, or no brick) sit the
  // compositing out: it runs over the others and the frame's root only, on a communicator of
  // theirs kept while the set stays the same. The set costs one reduction a frame.
  bool skip_empty_ranks = false;
};

// This rank's part of one frame before compositing.
struct Subimage {
  ViewSpec view;
  Camera camera;
  Image<RGBA32> image;     // full size, premultiplied; empty once handed to the compositor (a
                           // buffer kept for the next frame, so frames of one size allocate none)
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
  // The compositor's working image after composite_adopting() (RGBA32 only), for the next frame
  // to render into; `nonblank` is set to a rectangle outside which it is blank.
  Image<RGBA32> release_image(Rect& nonblank) {
    if constexpr (std::is_same_v<P, RGBA32>) {
      return compositor_.release_image(&nonblank);
    } else {
      nonblank = Rect{};
      return {};
    }
  }

 private:
  Compositor<P> compositor_;
  Image<P> converted_;
};

// A frame loop over `bricks` (which must outlive it), collective over `comm`: every rank makes
// it alike and calls render(), composite() and reshape() alike. A frame of the size of the last
// one allocates no image: the subimage is rendered into the buffer the compositor worked in
// last (or the last subimage), after clearing what of it may be non-blank.
template <class P>
class FrameLoop {
 public:
  // Builds the renderer's tables for `tf` and the compositor. Throws std::invalid_argument for
  // render or compositing options out of range (alike on every rank).
  FrameLoop(Communicator& comm, const SceneBricks& bricks, const TransferFunction& tf, const FrameSettings& settings)
      : comm_(&comm), bricks_(&bricks), settings_(settings),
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

  // A new image size and compositing options for the frames to come: the compositor (and the
  // part's) is made anew, the renderer's tables are kept; the same size and options change
  // nothing. The shape it leaves (its compositor and its blank buffer) is kept, so that going
  // back to it makes nothing: previews and full frames taking turns allocate nothing. Not
  // collective, but every rank must call it alike. Throws std::invalid_argument as the
  // constructor does, leaving the loop as it was.
  void reshape(std::int64_t width, std::int64_t height, const CompositeOptions& options) {
    if (width == settings_.width && height == settings_.height && options == settings_.compositing) return;
    std::optional<Shape> back;
    if (kept_ && kept_->width == width && kept_->height == height && kept_->options == options)
      back = std::move(kept_);
    else
      back.emplace(Shape{width, height, options, FrameCompositor<P>(*comm_, width, height, options), {}, {}});
    Shape leaving{settings_.width, settings_.height, settings_.compositing, std::move(compositor_), {}, {}};
    compositor_ = std::move(back->compositor);
    if (width != settings_.width || height != settings_.height) {
      // The blank buffer goes with its size: the subimage (not handed over) or the spare.
      if (subimage_.image.pixel_count() > 0) {
        leaving.spare = std::move(subimage_.image);
        leaving.spare_nonblank = stale_;
      } else {
        leaving.spare = std::move(spare_);
        leaving.spare_nonblank = spare_nonblank_;
      }
      subimage_.image = Image<RGBA32>();
      stale_ = Rect{};
      spare_ = std::move(back->spare);
      spare_nonblank_ = back->spare_nonblank;
    }
    kept_ = std::move(leaving);
    part_compositor_.reset();  // before the communicator it runs on
    part_.reset();
    members_.clear();  // the next frame that skips ranks makes the part's compositor anew
    part_ok_ = false;
    settings_.width = width;
    settings_.height = height;
    settings_.compositing = options;
  }

  // Casts the rays of the frames to come with `threads` threads (the tables are kept). Throws
  // std::invalid_argument for a count out of range, leaving it as it was. Not collective.
  void set_threads(int threads) {
    renderer_->set_threads(threads);
    settings_.rendering.threads = threads;
  }

  // Renders this rank's brick for `view` into subimage(), with the ranks' visibility order. Not
  // collective; throws std::invalid_argument (alike on every rank) for a view the camera or
  // the bricks' order refuses.
  Subimage& render(const ViewSpec& view) {
    Subimage& s = subimage_;
    s.view = view;
    s.camera = make_camera(view, bricks_->frame(), settings_.width, settings_.height);
    s.order = bricks_->order(s.camera);
    // A blank buffer of the frame's size: the compositor's of the last frame, or the last
    // subimage (not handed over), cleared where it may be non-blank.
    if (s.image.pixel_count() == 0 && spare_.pixel_count() > 0) {
      s.image = std::move(spare_);
      stale_ = spare_nonblank_;
      spare_ = Image<RGBA32>();
      spare_nonblank_ = Rect{};
    }
    if (s.image.width() == settings_.width && s.image.height() == settings_.height) clear(s.image, stale_);
    stale_ = Rect{};
    renderer_->render_into(s.camera, s.image, &s.stats);
    stale_ = s.stats.rect;
    if (prepared_) {
      s.stats.prepare_seconds = renderer_->prepare_seconds();
      s.stats.seconds += s.stats.prepare_seconds;
      s.stats.cpu_seconds += renderer_->prepare_cpu_seconds();
      prepared_ = false;
    }
    return s;
  }

  // Composites the subimage of the last render(), collectively; `adopt` hands it over as the
  // compositor's working image (no copy; it is then gone). With skip_empty_ranks, a rank left
  // out gets a frame with nothing in it (no image, no pixels, an empty piece).
  const CompositeFrame<P>& composite(FrameTarget target = {}, bool adopt = true) {
    compositing_ranks_ = comm_->size();
    final_nonblank_ = Rect{0, 0, settings_.width, settings_.height};
    if (settings_.skip_empty_ranks && take_part(target.root)) {
      target.root = part_rank_[static_cast<std::size_t>(target.root)];
      part_order_.clear();
      for (int r : subimage_.order)
        if (members_[static_cast<std::size_t>(r)]) part_order_.push_back(part_rank_[static_cast<std::size_t>(r)]);
      if (!part_compositor_) return idle_;
      return composite_on(*part_compositor_, part_order_, target, adopt);
    }
    return composite_on(compositor_, subimage_.order, target, adopt);
  }

  // The ranks that took part in the last frame's compositing (all of them unless some sat out).
  int ranks_compositing() const { return compositing_ranks_; }
  // After composite(): a rectangle outside which every pixel of the frame's final image is blank
  // (on the root; the whole image unless the compositor worked in the adopted subimage).
  Rect final_nonblank() const { return final_nonblank_; }

  Subimage& subimage() { return subimage_; }
  const SceneBricks& bricks() const { return *bricks_; }
  const FrameSettings& settings() const { return settings_; }

 private:
  // Whether this frame composites over part of the ranks (then members_, part_rank_ and the
  // part's compositor are this frame's), after one reduction of who has something to show.
  bool take_part(int root) {
    const int ranks = comm_->size();
    const bool lit = subimage_.stats.shaded > 0 || comm_->rank() == root;
    // The members as bits, 62 ranks to a sum.
    bool changed = members_.size() != static_cast<std::size_t>(ranks);
    members_.resize(static_cast<std::size_t>(ranks));
    int count = 0;
    for (int first = 0; first < ranks; first += 62) {
      const std::int64_t mine = lit && comm_->rank() - first < 62 && comm_->rank() >= first
                                    ? std::int64_t{1} << (comm_->rank() - first) : 0;
      const std::int64_t bits = comm_->sum(mine);
      for (int r = first; r < std::min(ranks, first + 62); ++r) {
        const bool in = (bits >> (r - first) & 1) != 0;
        changed = changed || members_[static_cast<std::size_t>(r)] != in;
        members_[static_cast<std::size_t>(r)] = in;
        count += in ? 1 : 0;
      }
    }
    compositing_ranks_ = ranks;
    // Everyone is in, or the method cannot run on the part's count: the whole communicator.
    if (count == ranks || (changed && !fits(count))) {
      if (changed) {
        part_compositor_.reset();  // before the communicator it runs on
        part_.reset();
        part_ok_ = false;
      }
      return false;
    }
    if (changed) {
      part_compositor_.reset();
      part_ = comm_->split(lit);
      if (part_) part_compositor_.emplace(*part_, settings_.width, settings_.height, part_options());
      part_rank_.assign(members_.size(), -1);
      int next = 0;
      for (std::size_t i = 0; i < members_.size(); ++i)
        if (members_[i]) part_rank_[i] = next++;
      idle_.width = settings_.width;
      idle_.height = settings_.height;
      part_ok_ = true;
    }
    if (!part_ok_) return false;
    compositing_ranks_ = count;
    return true;
  }

  // Composites the subimage on `compositor`; an adopted subimage's buffer comes back as the
  // spare for the next frame (the frame's spans still point into it until then).
  const CompositeFrame<P>& composite_on(FrameCompositor<P>& compositor, std::span<const int> order,
                                        FrameTarget target, bool adopt) {
    if constexpr (std::is_same_v<P, RGBA32>) {
      if (adopt) {
        const CompositeFrame<P>& frame = compositor.composite_adopting(std::move(subimage_.image), order, target);
        subimage_.image = Image<RGBA32>();
        stale_ = Rect{};
        spare_ = compositor.release_image(spare_nonblank_);
        final_nonblank_ = spare_nonblank_;
        return frame;
      }
    }
    return compositor.composite(subimage_.image, order, target);
  }

  // Blanks the pixels of `image` inside `rect`.
  static void clear(Image<RGBA32>& image, const Rect& rect) {
    const Rect r = intersect(rect, image.bounds());
    if (r.empty()) return;
    for (std::int64_t y = r.y0; y < r.y1; ++y) std::fill(&image.at(r.x0, y), &image.at(r.x0, y) + r.width(), RGBA32{});
  }

  CompositeOptions part_options() const {
    CompositeOptions options = settings_.compositing;
    options.order.clear();
    options.radix.clear();
    return options;
  }

  // Whether the compositing method runs on `ranks` ranks (the same answer on every rank).
  bool fits(int ranks) const {
    try {
      (void)plan_for(part_options(), ranks, 0, settings_.width, settings_.height, FormatOf<P>::value);
      return true;
    } catch (const std::exception&) {
      return false;
    }
  }

  Communicator* comm_;
  const SceneBricks* bricks_;
  FrameSettings settings_;
  TransferFunction tf_;
  FrameCompositor<P> compositor_;
  std::optional<BrickRenderer> renderer_;
  bool prepared_ = false;
  Subimage subimage_;
  Rect stale_;  // holds every pixel of subimage_.image that may be non-blank
  // The compositor's working image after an adopting frame, kept for the next one to render
  // into, and a rectangle holding its pixels that may be non-blank.
  Image<RGBA32> spare_;
  Rect spare_nonblank_;
  Rect final_nonblank_;  // final_nonblank()'s
  // Compositing over part of the ranks: who, their ranks in the part, its compositor.
  std::vector<bool> members_;
  std::vector<int> part_rank_, part_order_;
  std::unique_ptr<Communicator> part_;
  std::optional<FrameCompositor<P>> part_compositor_;
  bool part_ok_ = false;
  CompositeFrame<P> idle_;
  int compositing_ranks_ = 0;
  // The shape before the last reshape(): its size, options, compositor and blank buffer.
  struct Shape {
    std::int64_t width, height;
    CompositeOptions options;
    FrameCompositor<P> compositor;
    Image<RGBA32> spare;
    Rect spare_nonblank;
  };
  std::optional<Shape> kept_;
};

}  // namespace sortlast
