// The MPI driver: a compositor that lives across frames. Each frame starts this rank's
// RankCompositor on the caller's pixels where they lie, runs the rounds (RoundDriver), moves the
// pieces in place to the root (PieceGatherer) and gathers the statistics (StatisticsGather).
// The order the rounds run in is the rank compositor's Layout (composite/layout.hpp): this file
// takes one path for every method.
#include "sortlast/composite/compositor.hpp"

#include <algorithm>
#include <array>
#include <cstring>
#include <numeric>
#include <optional>
#include <stdexcept>

#include "sortlast/composite/piece_gatherer.hpp"
#include "sortlast/composite/rank_compositor.hpp"
#include "sortlast/composite/round_driver.hpp"
#include "sortlast/composite/serial_reference.hpp"
#include "sortlast/composite/statistics_gather.hpp"
#include "sortlast/composite/wire_pixel.hpp"

namespace sortlast {

// The per-frame work of a Compositor, behind one virtual call so that the wire pixel type is
// chosen once, at construction.
template <class P>
class FrameEngine {
 public:
  virtual ~FrameEngine() = default;
  // `adopted` (when not null) becomes the working image; otherwise `pixels` are copied in.
  virtual const CompositeFrame<P>& run(Image<P>* adopted, std::span<const P> pixels, std::span<const int> order,
                                       FrameTarget target) = 0;
  virtual Image<P> release_image(Rect* nonblank) = 0;
};

namespace {

void check_order(std::span<const int> order, int ranks) { positions_of(order, ranks); }

// Writes `order` (or the identity when empty) into `into` without allocating when the size is
// unchanged.
void resolve_order_into(std::span<const int> order, int ranks, std::vector<int>& into) {
  into.resize(static_cast<std::size_t>(ranks));
  if (order.empty()) std::iota(into.begin(), into.end(), 0);
  else if (order.size() == into.size()) std::copy(order.begin(), order.end(), into.begin());
  else check_order(order, ranks);  // throws: not a permutation of the ranks
}

// This rank's plan and every rank's final piece (which the root needs to gather). The one place
// that plans, so that a planner of one rank's plan can replace the full set here.
struct RankPlan {
  Plan plan;
  std::vector<Region> pieces;  // indexed by rank
};

RankPlan plan_for_rank(const CompositeOptions& options, int ranks, int rank, std::int64_t width, std::int64_t height,
                       PixelFormat format, std::span<const int> order, std::span<const Rect> content) {
  CompositeOptions o = options;
  o.order.assign(order.begin(), order.end());
  RankPlan out;
  out.plan = plan_for(o, ranks, rank, width, height, format, content);
  out.pieces = final_regions(schedule_options(o, content), width, height, o.order);
  return out;
}

template <class P, class W>
class WireEngine final : public FrameEngine<P> {
 public:
  WireEngine(Communicator& comm, std::int64_t width, std::int64_t height, CompositeOptions options)
      : comm_(comm), width_(width), height_(height), options_(std::move(options)),
        by_content_(parts_by_content(options_) && comm_.size() > 1) {
    resolve_order_into(options_.order, comm_.size(), scratch_order_);
    check_order(scratch_order_, comm_.size());
    if (by_content_) {
      shared_.assign(4 * static_cast<std::size_t>(comm_.size()), 0);
      content_.assign(static_cast<std::size_t>(comm_.size()), Rect{});
    }
    build(scratch_order_);
  }

  const CompositeFrame<P>& run(Image<P>* adopted, std::span<const P> pixels, std::span<const int> order,
                               FrameTarget target) override {
    const int ranks = comm_.size(), me = comm_.rank();
    if (target.root < 0 || target.root >= ranks)
      throw std::invalid_argument("root " + std::to_string(target.root) + " is not a rank of " + std::to_string(ranks));
    const std::size_t expected = static_cast<std::size_t>(width_ * height_);
    if (adopted ? (adopted->width() != width_ || adopted->height() != height_) : pixels.size() != expected)
      throw std::invalid_argument("composite got " +
                                  std::to_string(adopted ? adopted->pixel_count() : static_cast<std::int64_t>(pixels.size())) +
                                  " pixels for a compositor of " + std::to_string(width_) + "x" + std::to_string(height_));
    resolve_order_into(order.empty() ? std::span<const int>(options_.order) : order, ranks, scratch_order_);
    if (scratch_order_ != order_) {
      check_order(scratch_order_, ranks);
      build(scratch_order_);
    }

    comm_.barrier();
    Stopwatch frame_clock;
    // Alone, the subimage is the final image: the caller's own pixels are the result.
    // (Not for depth pixels, whose blank ones are first brought to their one all-zero form.)
    const bool alone = ranks == 1 && adopted == nullptr && operator_of<P> != Operator::depth;
    if (alone) {
      rank_->start_frame(image_.bounds(), 0);
    } else if (by_content_) {
      // Parts by content: this rank's bounding rectangle first, shared with every rank, which
      // all plan the same parts from the same rectangles.
      Stopwatch clock;
      const ImageView<P> view = adopted ? ImageView<P>(*adopted) : ImageView<P>(pixels.data(), width_, height_);
      const Rect bounds = bounding_rect(view, Rect{0, 0, width_, height_});
      const double t_bounds = clock.lap();
      const double t_share = share_content(bounds);
      load(adopted, pixels, &bounds, t_bounds);
      // What the search read that nothing reads after: the pixels outside the rectangle (the
      // rounds' own searches count what they read inside it).
      rank_->passes().bounds_scanned += width_ * height_ - bounds.area();
      if (rank_->rounds() > 0) rank_->add_comm_time(0, t_share);
    } else {
      load(adopted, pixels, nullptr, 0);
    }
    rounds_.run(comm_, *rank_);
    rank_->finish_frame();
    RankStats& stats = rank_->stats();
    PixelPasses& passes = rank_->passes();
    const bool gathering = !target.keep_distributed && ranks > 1;
    // The final image is in image order where it is kept: this rank's own piece first (the
    // layout puts it back; in image order already unless the layout is interleaved), and on the
    // root every other piece as the gather brings it into the rank's buffer.
    if (!gathering || me == target.root) rank_->put_back_result();
    Stopwatch gather_clock;
    if (gathering)
      gatherer_.gather(comm_, target.root, rank_->buffer(), rank_->bounds(), rank_->buffer_dirty(), passes,
                       [&](int r) { rank_->put_back(plan_.pieces[static_cast<std::size_t>(r)]); });
    stats.t_gather = gathering ? gather_clock.lap() : 0.0;
    stats.t_frame = frame_clock.lap();
    dirty_ = rank_->dirty();
    statistics_.gather(comm_, target.root, stats);

    frame_.width = width_;
    frame_.height = height_;
    frame_.pixels = alone ? pixels : std::span<const P>(image_.data(), expected);
    frame_.image = !target.keep_distributed && me == target.root ? frame_.pixels : std::span<const P>();
    frame_.piece = target.keep_distributed || me != target.root ? plan_.plan.result : whole_image(width_, height_);
    frame_.stats = stats;
    frame_.passes = passes;
    if (me == target.root) {
      frame_.all = statistics_.all();
      frame_.summary = summarize(frame_.all);
      frame_.t_frame = frame_.summary.t_frame;
    } else {
      frame_.all.clear();
      frame_.summary = Summary{};
      frame_.t_frame = 0;
    }
    return frame_;
  }

  Image<P> release_image(Rect* nonblank) override {
    if (frame_.pixels.data() != image_.data()) {  // P = 1: the result is the caller's pixels
      Image<P> copy(width_, height_);
      std::copy(frame_.pixels.begin(), frame_.pixels.end(), copy.data());
      if (nonblank) *nonblank = copy.bounds();
      return copy;
    }
    if (nonblank) *nonblank = intersect(dirty_, image_.bounds());
    Image<P> out = std::move(image_);
    image_ = Image<P>();
    dirty_ = Rect{};
    return out;
  }

 private:
  // Plans for `order` (with parts by content, for the rectangles last shared) and sizes every
  // buffer for that plan (buffers only grow). The rank compositor's layout keeps its buffer when
  // only the order changes.
  void build(const std::vector<int>& order) {
    const int ranks = comm_.size(), me = comm_.rank();
    RankPlan plan = plan_for_rank(options_, ranks, me, width_, height_, FormatOf<P>::value, order, content_);
    order_ = order;
    install(std::move(plan));
  }

  // Shares `bounds`, this rank's bounding rectangle, with every rank (one reduction), and plans
  // again when the rectangles move the parts. Returns the reduction's seconds.
  double share_content(const Rect& bounds) {
    const auto me = static_cast<std::size_t>(comm_.rank());
    std::fill(shared_.begin(), shared_.end(), 0);
    const std::array<std::int64_t, 4> mine = bounds.empty() ? std::array<std::int64_t, 4>{}
                                                            : std::array{bounds.x0, bounds.y0, bounds.x1, bounds.y1};
    std::copy(mine.begin(), mine.end(), shared_.begin() + static_cast<std::ptrdiff_t>(4 * me));
    Stopwatch clock;
    comm_.reduce_all(shared_, Communicator::Reduction::sum);
    const double seconds = clock.lap();
    bool same = true;
    for (std::size_t r = 0; r < content_.size(); ++r) {
      const Rect rect{shared_[4 * r], shared_[4 * r + 1], shared_[4 * r + 2], shared_[4 * r + 3]};
      same = same && rect == content_[r];
      content_[r] = rect;
    }
    if (same) return seconds;
    RankPlan next = plan_for_rank(options_, comm_.size(), comm_.rank(), width_, height_, FormatOf<P>::value, order_,
                                  content_);
    if (next.plan != plan_.plan || next.pieces != plan_.pieces) install(std::move(next));
    return seconds;
  }

  // Makes `plan` (for order_) this rank's, and sizes every buffer for it.
  void install(RankPlan plan) {
    const int ranks = comm_.size(), me = comm_.rank();
    plan_ = std::move(plan);
    const EncodingKind kind = options_.method.encoding;
    if (rank_) rank_->set_plan(plan_.plan);
    else rank_.emplace(image_, width_, height_, plan_.plan, kind, me);
    std::vector<Region> pieces(plan_.pieces.size());
    for (std::size_t r = 0; r < pieces.size(); ++r) pieces[r] = rank_->in_buffer(plan_.pieces[r]);
    gatherer_.size_for(std::move(pieces), rank_->buffer_width(), rank_->buffer_height(), uses_rect(kind));
    rounds_.size_for(*rank_, comm_, gatherer_.most_in_flight());
    statistics_.size_for(ranks, plan_.plan.rounds.size());
  }

  // Starts the rank's frame on this frame's subimage: the caller's pixels where they are (the
  // rounds encode from them and combine the first message with them; the rank's layout maps
  // them in), or an adopted image, which becomes the working image.
  // `known`: the subimage's bounding rectangle, found in `known_seconds` (parts by content), or
  // null.
  void load(Image<P>* adopted, std::span<const P> pixels, const Rect* known, double known_seconds) {
    const std::int64_t n = width_ * height_;
    if (adopted) {
      Stopwatch clock;
      image_ = std::move(*adopted);
      // Depth pixels: every blank one in its one all-zero form.
      std::int64_t cleared = 0;
      if constexpr (operator_of<P> == Operator::depth) {
        clear_blank_pixels(image_.data(), n);
        cleared = n;
      }
      const bool rect = uses_rect(options_.method.encoding) && !known;
      const Rect bounds = known ? *known : rect ? bounding_rect(image_) : image_.bounds();
      rank_->start_frame(bounds, clock.lap() + known_seconds);
      rank_->passes().cleared += cleared;
      rank_->passes().bounds_scanned += rect ? n : 0;
      return;
    }
    if (image_.width() != width_ || image_.height() != height_) {
      image_ = Image<P>(width_, height_);
      dirty_ = Rect{};
    }
    // No pass over the subimage first (unless the parts go by content): the rectangle
    // encodings find the bounding rectangle of each region of the first round as they reach it
    // (RankCompositor::start_frame).
    rank_->start_frame_from(pixels.data(), known ? *known : image_.bounds(), known_seconds, dirty_);
  }

  Communicator& comm_;
  std::int64_t width_, height_;
  CompositeOptions options_;
  bool by_content_;                    // parts by content (parts_by_content, on more than one rank)
  std::vector<std::int64_t> shared_;   // every rank's bounding rectangle as 4 numbers, by rank
  std::vector<Rect> content_;          // the rectangles the plan was made for (empty: fixed parts)
  std::vector<int> order_, scratch_order_;
  RankPlan plan_;
  Image<P> image_;
  Rect dirty_;  // holds every pixel of image_ that may be non-blank
  std::optional<RankCompositor<P, W>> rank_;
  RoundDriver<P, W> rounds_;
  PieceGatherer<P> gatherer_;
  StatisticsGather statistics_;
  CompositeFrame<P> frame_;
};

// The reference method, behind the same interface: composites on rank 0 with serial_composite
// (not allocation-free; it is the reference).
template <class P>
class SerialEngine final : public FrameEngine<P> {
 public:
  SerialEngine(Communicator& comm, std::int64_t width, std::int64_t height, CompositeOptions options)
      : comm_(comm), width_(width), height_(height), options_(std::move(options)),
        piece_(plan_for(options_, comm_.size(), comm_.rank(), width_, height_, FormatOf<P>::value).result) {
    resolve_order_into(options_.order, comm_.size(), order_);
  }

  const CompositeFrame<P>& run(Image<P>* adopted, std::span<const P> pixels, std::span<const int> order,
                               FrameTarget target) override {
    if (target.root != 0) throw std::invalid_argument("method 'serial' composites on rank 0 only");
    resolve_order_into(order.empty() ? std::span<const int>(options_.order) : order, comm_.size(), order_);
    check_order(order_, comm_.size());
    Image<P> local;
    if (adopted) {
      local = std::move(*adopted);
    } else {
      if (pixels.size() != static_cast<std::size_t>(width_ * height_))
        throw std::invalid_argument("composite got " + std::to_string(pixels.size()) + " pixels for a compositor of " +
                                    std::to_string(width_) + "x" + std::to_string(height_));
      local = Image<P>(width_, height_);
      std::copy(pixels.begin(), pixels.end(), local.data());
    }
    if (local.width() != width_ || local.height() != height_)
      throw std::invalid_argument("composite got an image of another size than the compositor's");
    comm_.barrier();
    Stopwatch clock;
    CompositeResult<P> result = serial_composite(comm_, std::move(local), order_);
    const double t_frame = comm_.max(clock.lap());
    image_ = comm_.rank() == 0 ? std::move(result.image) : Image<P>(width_, height_);
    frame_.width = width_;
    frame_.height = height_;
    frame_.pixels = std::span<const P>(image_.data(), image_.pixels().size());
    frame_.image = comm_.rank() == 0 && !target.keep_distributed ? frame_.pixels : std::span<const P>();
    frame_.piece = piece_;
    frame_.stats = result.stats;
    frame_.stats.t_frame = t_frame;
    frame_.all = result.all;
    for (RankStats& r : frame_.all) r.t_frame = t_frame;
    frame_.summary = result.summary;
    frame_.summary.t_frame = comm_.rank() == 0 ? t_frame : 0;
    frame_.t_frame = frame_.summary.t_frame;
    return frame_;
  }

  Image<P> release_image(Rect* nonblank) override {
    if (nonblank) *nonblank = image_.bounds();
    return std::move(image_);
  }

 private:
  Communicator& comm_;
  std::int64_t width_, height_;
  CompositeOptions options_;
  Region piece_;  // the serial plan's result: the whole image on rank 0
  std::vector<int> order_;
  Image<P> image_;
  CompositeFrame<P> frame_;
};

}  // namespace

std::string_view part_choice_name(PartChoice choice) {
  switch (choice) {
    case PartChoice::automatic: return "auto";
    case PartChoice::fixed: return "fixed";
    case PartChoice::content: return "content";
  }
  return "?";
}

PartChoice parse_part_choice(std::string_view name) {
  for (const PartChoice c : {PartChoice::automatic, PartChoice::fixed, PartChoice::content})
    if (part_choice_name(c) == name) return c;
  throw std::invalid_argument("unknown part choice '" + std::string(name) + "' (expected auto, fixed or content)");
}

bool parts_by_content(const CompositeOptions& options) {
  const bool takes = traits(options.method.schedule).by_content;
  switch (options.parts) {
    case PartChoice::fixed: return false;
    case PartChoice::automatic: return takes && options.method.encoding != EncodingKind::full && options.op == Operator::over;
    case PartChoice::content:
      if (!takes)
        throw std::invalid_argument("parts by content need the " + schedules_by_content() + " schedule, not method '" +
                                    method_name(options.method) + "'");
      if (options.op != Operator::over) throw std::invalid_argument("parts by content need the over operator");
      return true;
  }
  return false;
}

ScheduleOptions schedule_options(const CompositeOptions& options, std::span<const Rect> content) {
  ScheduleOptions s{options.method.schedule, options.remainder, options.radix};
  if (!content.empty() && parts_by_content(options)) s.content.assign(content.begin(), content.end());
  return s;
}

namespace {

// The order of `options` (the identity when empty), after the checks every plan needs.
std::vector<int> checked_order(const CompositeOptions& options, int ranks, PixelFormat format) {
  check_operator(options.op, format);
  parts_by_content(options);  // throws for parts by content the method cannot take
  visit_format(format, [&](auto pixel) { visit_wire<decltype(pixel)>(options.wire, [](auto) {}); });
  std::vector<int> order = options.order;
  if (order.empty()) {
    order.resize(static_cast<std::size_t>(ranks));
    std::iota(order.begin(), order.end(), 0);
  }
  positions_of(order, ranks);  // throws unless a permutation
  return order;
}

// The plan of the reference method: no rounds; every image is gathered to rank 0, which
// composites them and owns the whole image. It takes any wire format and part choice (it sends
// the pixels as they are), so only the operator and the order are checked.
Plan serial_plan(const CompositeOptions& options, int ranks, int rank, std::int64_t width, std::int64_t height,
                 PixelFormat format) {
  check_operator(options.op, format);
  if (ranks < 1) throw std::invalid_argument("need at least one rank");
  if (rank < 0 || rank >= ranks)
    throw std::invalid_argument("rank " + std::to_string(rank) + " is not one of the " + std::to_string(ranks) + " ranks");
  if (!options.order.empty()) positions_of(options.order, ranks);  // throws unless a permutation
  Plan plan;
  if (rank == 0) plan.result = whole_image(width, height);
  return plan;
}

}  // namespace

Plan plan_for(const CompositeOptions& options, int ranks, int rank, std::int64_t width, std::int64_t height,
              PixelFormat format, std::span<const Rect> content) {
  if (options.method.serial) return serial_plan(options, ranks, rank, width, height, format);
  return make_plan(schedule_options(options, content), width, height, checked_order(options, ranks, format), rank);
}

std::vector<Plan> plans_for(const CompositeOptions& options, int ranks, std::int64_t width, std::int64_t height,
                            PixelFormat format, std::span<const Rect> content) {
  std::vector<Plan> plans;
  plans.reserve(static_cast<std::size_t>(std::max(ranks, 1)));
  for (int r = 0; r < std::max(ranks, 1); ++r) plans.push_back(plan_for(options, ranks, r, width, height, format, content));
  return plans;
}

template <class P>
Compositor<P>::Compositor(Communicator& comm, std::int64_t width, std::int64_t height, CompositeOptions options) {
  if (width < 0 || height < 0) throw std::invalid_argument("image size must not be negative");
  check_operator(options.op, FormatOf<P>::value);
  if (options.method.serial) {
    engine_ = std::make_unique<SerialEngine<P>>(comm, width, height, std::move(options));
    return;
  }
  // The engine plans once, and refuses options before it sizes any buffer.
  engine_ = visit_wire<P>(options.wire, [&](auto wire) -> std::unique_ptr<FrameEngine<P>> {
    return std::make_unique<WireEngine<P, decltype(wire)>>(comm, width, height, options);
  });
}

template <class P>
Compositor<P>::~Compositor() = default;
template <class P>
Compositor<P>::Compositor(Compositor&&) noexcept = default;
template <class P>
Compositor<P>& Compositor<P>::operator=(Compositor&&) noexcept = default;

template <class P>
const CompositeFrame<P>& Compositor<P>::composite(std::span<const P> pixels, std::span<const int> order,
                                                  FrameTarget target) {
  return engine_->run(nullptr, pixels, order, target);
}

template <class P>
const CompositeFrame<P>& Compositor<P>::composite(Image<P>&& image, std::span<const int> order, FrameTarget target) {
  return engine_->run(&image, {}, order, target);
}

template <class P>
Image<P> Compositor<P>::release_image(Rect* nonblank) {
  return engine_->release_image(nonblank);
}

template <class P>
CompositeResult<P> composite(Communicator& comm, Image<P> local, const CompositeOptions& options) {
  Compositor<P> compositor(comm, local.width(), local.height(), options);
  const CompositeFrame<P>& frame = compositor.composite(std::move(local));
  CompositeResult<P> result;
  result.stats = frame.stats;
  result.all = frame.all;
  result.summary = frame.summary;
  if (!frame.image.empty()) result.image = compositor.release_image();
  return result;
}

template class Compositor<GA64>;
template class Compositor<RGBA32>;
template class Compositor<GA32>;
template class Compositor<RGBA8>;
template class Compositor<RGBA8Floor>;
template class Compositor<RGBAZ32>;

template CompositeResult<GA64> composite(Communicator&, Image<GA64>, const CompositeOptions&);
template CompositeResult<RGBA32> composite(Communicator&, Image<RGBA32>, const CompositeOptions&);
template CompositeResult<GA32> composite(Communicator&, Image<GA32>, const CompositeOptions&);
template CompositeResult<RGBA8> composite(Communicator&, Image<RGBA8>, const CompositeOptions&);
template CompositeResult<RGBA8Floor> composite(Communicator&, Image<RGBA8Floor>, const CompositeOptions&);
template CompositeResult<RGBAZ32> composite(Communicator&, Image<RGBAZ32>, const CompositeOptions&);

}  // namespace sortlast
