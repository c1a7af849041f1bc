// The compositing driver: every rank passes its full-size subimage; rank 0 gets the final image.
#pragma once

#include <memory>
#include <span>
#include <string_view>
#include <vector>

#include "sortlast/comm/communicator.hpp"
#include "sortlast/composite/method.hpp"
#include "sortlast/composite/statistics.hpp"
#include "sortlast/encode/encoding.hpp"  // max_message_bytes, which callers reached through here
#include "sortlast/image/image.hpp"
#include "sortlast/schedule/schedule.hpp"

namespace sortlast {

// Which part of a round's split each rank keeps (radixk and direct; bs and bsi always use the
// fixed choice of the paper): `fixed`, member j of a round keeps part j; `content`, every call
// first shares the ranks' bounding rectangles (one reduction of 4 P numbers) and each round's
// parts go where they cover the most pixels already, so that the fewest travel
// (schedule/content_parts.cpp); `automatic`, content for radixk and direct with an encoding
// that sends only some pixels, fixed otherwise.
enum class PartChoice { automatic, fixed, content };
std::string_view part_choice_name(PartChoice choice);
PartChoice parse_part_choice(std::string_view name);  // auto, fixed or content; throws otherwise

struct CompositeOptions {
  Method method;
  // Ranks front to back: order[0] is nearest the viewer. Empty means 0, 1, ..., P-1.
  std::vector<int> order = {};
  // How bs and bsi run on a process count that is not a power of two.
  Remainder remainder = Remainder::telescope;
  // radixk: the k of each round (product = P); empty means default_radix(P).
  std::vector<int> radix = {};
  // How pixels travel between ranks; compositing itself stays in the image's format.
  WireFormat wire = WireFormat::native;
  // over (the colour formats) or depth (rgbaz32 only; the order then only breaks ties, the rank
  // earlier in it winning, so without one the lower rank wins). With depth, blank pixels of the
  // result are all-zero bytes (mark_background writes them as depth +inf).
  Operator op = Operator::over;
  PartChoice parts = PartChoice::automatic;

  bool operator==(const CompositeOptions&) const = default;
};

// Whether `options` give parts by content (PartChoice::automatic resolved), as the method's
// schedule row allows. Throws std::invalid_argument for PartChoice::content with a schedule whose
// row does not take them (bs, bsi, bsir, and `serial`, whose schedule is bs).
bool parts_by_content(const CompositeOptions& options);

// The schedule options of `options` (the method's schedule with its tuning), with `content`
// (every rank's bounding rectangle, by rank) when the parts go by content.
ScheduleOptions schedule_options(const CompositeOptions& options, std::span<const Rect> content = {});

// The plan of `rank` alone for `options` on `ranks` ranks and a width x height image (no other
// rank's plan is built), after the checks composite() makes; throws std::invalid_argument as
// composite() does. Used to refuse options before any work. `content`: as schedule_options();
// with parts by content and no content, the plan of blank images (the fixed parts). For `serial`
// the plan of the reference: no rounds, every image gathered to rank 0, which owns the whole.
Plan plan_for(const CompositeOptions& options, int ranks, int rank, std::int64_t width, std::int64_t height,
              PixelFormat format, std::span<const Rect> content = {});

// The plans of every rank (for the simulator, which runs them all), after the same checks.
std::vector<Plan> plans_for(const CompositeOptions& options, int ranks, std::int64_t width, std::int64_t height,
                            PixelFormat format, std::span<const Rect> content = {});

template <class P>
struct CompositeResult {
  Image<P> image;               // the final image on rank 0; empty on other ranks
  RankStats stats;              // this rank's measurements
  std::vector<RankStats> all;   // every rank's measurements, on rank 0 only
  Summary summary;              // totals over ranks, on rank 0 only
};

// Composites the subimages of all ranks of `comm` with `options.op` ("over" in `options.order`, or
// depth). Every rank must pass an image of the same size. Throws std::invalid_argument (on every
// rank alike) for options the process count or image does not allow, an order that is not a
// permutation, or an operator the pixel format does not take.
// `local` is consumed: it becomes the working buffer. A one-frame shell over Compositor.
template <class P>
CompositeResult<P> composite(Communicator& comm, Image<P> local, const CompositeOptions& options);

// Where a frame's result goes: gathered on `root`, or left where compositing ends (each rank
// keeps its piece and its region; IceT's collection off).
struct FrameTarget {
  int root = 0;
  bool keep_distributed = false;
};

// What one frame left on this rank. The spans point into the compositor and stay valid until
// its next call.
template <class P>
struct CompositeFrame {
  std::int64_t width = 0, height = 0;
  // On the root after a gather: the final image, width x height pixels, row-major, premultiplied.
  // Empty on other ranks and when the image is kept distributed.
  std::span<const P> image;
  // This rank's working image (width x height), set on every rank. On the root and in a call
  // kept distributed, its pixels in `piece` are this rank's part of the final image; the others
  // are scratch (and on the other ranks after a gather, all of it may be: an interleaved
  // layout's piece is put back in image order on the root only, composite/layout.hpp).
  std::span<const P> pixels;
  Region piece;                // this rank's part of the final image
  RankStats stats;             // this rank's measurements (stats.t_frame: its own)
  PixelPasses passes;          // the pixels this rank's call moved through memory, by pass
  std::vector<RankStats> all;  // every rank's, on the root only
  Summary summary;             // totals over ranks, on the root only
  double t_frame = 0;          // on the root: summary.t_frame, the call's wall time as the user sees it
};

template <class P>
class FrameEngine;

// A compositor that lives across frames: made once per communicator, image size, pixel format
// and options, it owns this rank's plan (rebuilt only when the visibility order changes, or with
// parts by content when the parts move) and every send, receive and encode buffer and the
// working image, so that its second and later calls with the same order and the same bounding
// rectangles allocate nothing. Every rank of `comm` makes one and calls it alike.
template <class P>
class Compositor {
 public:
  // Throws std::invalid_argument (on every rank alike) for options the process count or image
  // size does not allow; `options.order` is the order used when a call passes none.
  Compositor(Communicator& comm, std::int64_t width, std::int64_t height, CompositeOptions options);
  ~Compositor();
  Compositor(Compositor&&) noexcept;
  Compositor& operator=(Compositor&&) noexcept;

  // One frame. `pixels`: this rank's width*height premultiplied pixels, row-major; read, not
  // kept (only the rows of their bounding rectangle are copied). `order`: ranks front to back
  // (empty: the options' order, whose empty is rank order). Starts with a barrier, so t_frame
  // counts from a common start. At P = 1 the result spans are `pixels` themselves. Throws std::invalid_argument for a wrong pixel count, root or
  // order; WireError for a malformed message (the compositor is then unusable).
  const CompositeFrame<P>& composite(std::span<const P> pixels, std::span<const int> order = {},
                                     FrameTarget target = {});
  // The same, taking `image` (width x height) as the working image instead of copying it.
  const CompositeFrame<P>& composite(Image<P>&& image, std::span<const int> order = {}, FrameTarget target = {});

  // Hands over the working image (the final image on the root after a gather; at P = 1 after a
  // call with a span, a copy of that span); the next call makes a new one, or adopts one. The
  // spans of the last frame keep pointing into the image handed over. `nonblank`, when given, is
  // set to a rectangle outside which every pixel of it is blank (clearing it blanks the image).
  Image<P> release_image(Rect* nonblank = nullptr);

 private:
  std::unique_ptr<FrameEngine<P>> engine_;
};

}  // namespace sortlast
