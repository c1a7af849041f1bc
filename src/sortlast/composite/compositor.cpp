// The MPI driver: a compositor that lives across frames. Each frame carries out this rank's plan
// with a RankCompositor, overlapping each round's messages with the pixel work (receives posted
// at once, sends encoded and posted one by one, each received message combined as soon as it
// and those before it in plan order have arrived), then gathers the pieces, sparse, on the root.
#include "sortlast/composite/compositor.hpp"

#include <algorithm>
#include <cstring>
#include <numeric>
#include <optional>
#include <stdexcept>

#include "sortlast/composite/fault_injection.hpp"
#include "sortlast/composite/gather.hpp"
#include "sortlast/composite/rank_compositor.hpp"
#include "sortlast/composite/serial_reference.hpp"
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
  virtual Image<P> release_image() = 0;
};

namespace {

constexpr int kRoundTagBase = 1000;
constexpr int kGatherTag = 900;
constexpr int kStatsTag = 901;
using RequestHandle = Communicator::RequestHandle;

// Receive storage that is not written when it grows: the pages are touched first by MPI.
using ReceiveBuffer = std::vector<std::byte, ZeroedAllocator<std::byte>>;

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
                       PixelFormat format, std::span<const int> order) {
  CompositeOptions o = options;
  o.order.assign(order.begin(), order.end());
  RankPlan out;
  out.plan = plan_for(o, ranks, rank, width, height, format);
  out.pieces = final_regions(schedule_options(o), width, height, o.order);
  return out;
}

// The smallest rectangle holding every non-blank pixel of a width x height row-major image.
template <class P>
Rect bounds_of(const P* pixels, std::int64_t width, std::int64_t height) {
  std::int64_t x0 = width, x1 = 0, y0 = height, y1 = 0;
  for (std::int64_t y = 0; y < height; ++y) {
    const P* row = pixels + y * width;
    const std::int64_t first = first_nonblank(row, width);
    if (first == width) continue;
    y0 = std::min(y0, y);
    y1 = y + 1;
    x0 = std::min(x0, first);
    x1 = std::max(x1, end_of_nonblank(row, width));
  }
  const Rect r{x0, y0, x1, y1};
  return r.empty() ? Rect{} : r;
}

template <class P>
void clear_span(P* pixels, const Span& s) {
  if (s.step == 1) std::fill(pixels + s.start, pixels + s.start + s.count, P{});
  else
    for (std::int64_t i = 0; i < s.count; ++i) pixels[s.start + i * s.step] = P{};
}

// Makes `image` equal to `pixels` (whose non-blank pixels lie in `bounds`) writing only the
// rows of `bounds` and the pixels of `dirty` (the only ones that may be non-blank now).
template <class P>
void load_sparse(Image<P>& image, const P* pixels, const Rect& bounds, const Rect& dirty) {
  const std::int64_t w = image.width();
  P* out = image.data();
  const Rect rows = unite(bounds, dirty);
  for (std::int64_t y = rows.y0; y < rows.y1; ++y) {
    P* row = out + y * w;
    const bool in_bounds = y >= bounds.y0 && y < bounds.y1;
    const bool in_dirty = y >= dirty.y0 && y < dirty.y1;
    if (in_bounds) std::copy(pixels + y * w + bounds.x0, pixels + y * w + bounds.x1, row + bounds.x0);
    if (!in_dirty) continue;
    if (!in_bounds) {
      std::fill(row + dirty.x0, row + dirty.x1, P{});
      continue;
    }
    if (dirty.x0 < bounds.x0) std::fill(row + dirty.x0, row + std::min(dirty.x1, bounds.x0), P{});
    if (dirty.x1 > bounds.x1) std::fill(row + std::max(dirty.x0, bounds.x1), row + dirty.x1, P{});
  }
}

template <class P, class W>
class WireEngine final : public FrameEngine<P> {
 public:
  WireEngine(Communicator& comm, std::int64_t width, std::int64_t height, CompositeOptions options)
      : comm_(comm), width_(width), height_(height), options_(std::move(options)) {
    resolve_order_into(options_.order, comm_.size(), scratch_order_);
    check_order(scratch_order_, comm_.size());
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
    if (alone) rank_->start_frame(image_.bounds(), 0);
    else load(adopted, pixels);
    run_rounds();
    RankStats& stats = rank_->stats();
    Rect final_dirty = rank_->dirty();
    const bool gathering = !target.keep_distributed && ranks > 1;
    // A reordered plan gathers the pieces as ranges of the reordered row and restores the image
    // order once, on the root; a piece kept where it is is restored by its rank.
    if (reordered_ && !gathering) final_dirty = restore_piece();
    Stopwatch gather_clock;
    if (gathering && reordered_) gather_reordered(target.root, final_dirty);
    else if (gathering) gather(target.root, final_dirty);
    stats.t_gather = gathering ? gather_clock.lap() : 0.0;
    stats.t_frame = frame_clock.lap();
    dirty_ = final_dirty;
    gather_stats(target.root);

    frame_.width = width_;
    frame_.height = height_;
    frame_.pixels = alone ? pixels : std::span<const P>(image_.data(), expected);
    frame_.image = !target.keep_distributed && me == target.root ? frame_.pixels : std::span<const P>();
    frame_.piece = target.keep_distributed || me != target.root ? plan_.plan.result : whole_image(width_, height_);
    frame_.stats = stats;
    if (me == target.root) {
      frame_.all = all_;
      frame_.summary = summarize(all_);
      frame_.t_frame = frame_.summary.t_frame;
    } else {
      frame_.all.clear();
      frame_.summary = Summary{};
      frame_.t_frame = 0;
    }
    return frame_;
  }

  Image<P> release_image() override {
    if (frame_.pixels.data() != image_.data()) {  // P = 1: the result is the caller's pixels
      Image<P> copy(width_, height_);
      std::copy(frame_.pixels.begin(), frame_.pixels.end(), copy.data());
      return copy;
    }
    Image<P> out = std::move(image_);
    image_ = Image<P>();
    dirty_ = Rect{};
    return out;
  }

 private:
  // Plans for `order` and sizes every buffer for that plan (buffers only grow).
  void build(const std::vector<int>& order) {
    const int ranks = comm_.size(), me = comm_.rank();
    plan_ = plan_for_rank(options_, ranks, me, width_, height_, FormatOf<P>::value, order);
    order_ = order;
    const EncodingKind kind = options_.method.encoding;
    std::size_t most_receives = 0, most_sends = 0;
    for (const Round& r : plan_.plan.rounds) {
      most_receives = std::max(most_receives, r.receives.size());
      most_sends = std::max(most_sends, r.sends.size());
    }
    if (receive_slots_.size() < most_receives) receive_slots_.resize(most_receives);
    if (send_messages_.size() < most_sends) send_messages_.resize(most_sends);
    for (const Round& r : plan_.plan.rounds) {
      for (std::size_t i = 0; i < r.receives.size(); ++i) {
        const std::size_t need = max_message_bytes(kind, r.receives[i].region, width_, sizeof(W));
        if (receive_slots_[i].size() < need) receive_slots_[i].resize(need);
      }
      for (std::size_t i = 0; i < r.sends.size(); ++i)
        send_messages_[i].reserve(max_message_bytes(kind, r.sends[i].region, width_, sizeof(W)));
    }
    std::size_t most_in_flight = static_cast<std::size_t>(ranks);  // the gathers' receives on the root
    for (const Round& r : plan_.plan.rounds) most_in_flight = std::max(most_in_flight, r.receives.size() + r.sends.size());
    comm_.reserve_requests(most_in_flight);
    receive_handles_.assign(std::max(receive_handles_.size(), most_receives), Communicator::kNoRequest);
    send_handles_.assign(std::max(send_handles_.size(), most_sends), Communicator::kNoRequest);
    arrived_.assign(std::max(arrived_.size(), most_receives), 0);
    lengths_.assign(std::max(lengths_.size(), most_receives), 0);

    const std::size_t record = serialized_length(plan_.plan.rounds.size());
    my_record_.assign(record, 0.0);
    all_records_.assign(record * static_cast<std::size_t>(ranks), 0.0);
    all_.resize(static_cast<std::size_t>(ranks));
    stats_handles_.assign(static_cast<std::size_t>(ranks), Communicator::kNoRequest);

    reordered_ = runs_reordered(plan_.plan, kind);
    if (reordered_) {
      // The layout depends on P and the image size alone, so the row and what it may still hold
      // (row_dirty_) stay valid when only the order changes.
      if (layout_.pixels() != width_ * height_ || layout_.classes() != plan_.plan.interleave_classes) {
        layout_ = InterleavedLayout(width_ * height_, plan_.plan.interleave_classes);
        row_ = Image<P>(width_ * height_, 1);
        row_dirty_ = Rect{};
      }
      row_plan_ = reordered_plan(plan_.plan, layout_, width_, height_);
      row_pieces_.resize(plan_.pieces.size());
      for (std::size_t r = 0; r < plan_.pieces.size(); ++r)
        row_pieces_[r] = reordered_region(plan_.pieces[r], layout_, width_, height_);
      rank_.emplace(row_, row_plan_, kind, me);
    } else {
      rank_.emplace(image_, plan_.plan, kind, me);
    }

    // The gather: every other rank's piece into one buffer on any root (the root may change
    // between frames), this rank's piece into one message; a reordered plan's pieces are ranges
    // of the reordered row.
    const std::vector<Region>& pieces = reordered_ ? row_pieces_ : plan_.pieces;
    const std::int64_t piece_width = reordered_ ? layout_.pixels() : width_;
    gather_offsets_.assign(static_cast<std::size_t>(ranks) + 1, 0);
    for (int r = 0; r < ranks; ++r)
      gather_offsets_[static_cast<std::size_t>(r) + 1] =
          gather_offsets_[static_cast<std::size_t>(r)] + max_message_bytes(kind, pieces[static_cast<std::size_t>(r)], piece_width, sizeof(P));
    if (ranks > 1 && gather_buffer_.size() < gather_offsets_.back()) gather_buffer_.resize(gather_offsets_.back());
    piece_message_.reserve(max_message_bytes(kind, pieces[static_cast<std::size_t>(me)], piece_width, sizeof(P)));
    gather_handles_.assign(static_cast<std::size_t>(ranks), Communicator::kNoRequest);
  }

  // Puts this frame's subimage into the working image and starts the rank's frame.
  void load(Image<P>* adopted, std::span<const P> pixels) {
    if (reordered_) return load_reordered(adopted, pixels);
    const bool rect = uses_rect(options_.method.encoding);
    Stopwatch clock;
    Rect bounds;
    if (adopted) {
      image_ = std::move(*adopted);
      if constexpr (operator_of<P> == Operator::depth) clear_blank_pixels(image_.data(), image_.pixel_count());
      bounds = rect ? bounding_rect(image_) : image_.bounds();
    } else {
      if (image_.width() != width_ || image_.height() != height_) {
        image_ = Image<P>(width_, height_);
        dirty_ = Rect{};
      }
      bounds = bounds_of(pixels.data(), width_, height_);
      const double bounds_seconds = clock.lap();
      load_sparse(image_, pixels.data(), bounds, dirty_);
      if constexpr (operator_of<P> == Operator::depth)
        for (std::int64_t y = bounds.y0; y < bounds.y1; ++y) clear_blank_pixels(&image_.at(bounds.x0, y), bounds.width());
      rank_->start_frame(bounds, bounds_seconds);
      return;
    }
    rank_->start_frame(bounds, clock.lap());
  }

  // The reordered plan's load: the rows of the subimage's bounding rectangle go straight from
  // the caller's pixels (or the adopted image) into the reordered row, in place of the copy into
  // the working image; what the last frame left in the row is cleared. The working image gets
  // only this rank's final piece, after the rounds (restore_piece).
  void load_reordered(Image<P>* adopted, std::span<const P> pixels) {
    const P* from = nullptr;
    Rect bounds;
    if (adopted) {
      image_ = std::move(*adopted);
      if constexpr (operator_of<P> == Operator::depth) clear_blank_pixels(image_.data(), image_.pixel_count());
      from = image_.data();
      bounds = bounds_of(from, width_, height_);
      dirty_ = bounds;  // the adopted pixels stay in the working image, outside this rank's piece
    } else {
      if (image_.width() != width_ || image_.height() != height_) {
        image_ = Image<P>(width_, height_);
        dirty_ = Rect{};
      }
      from = pixels.data();
      bounds = bounds_of(from, width_, height_);
    }
    const auto [held_first, held_last] = layout_.reorder_range(from, bounds.y0 * width_, bounds.y1 * width_, row_dirty_.x0,
                                                               row_dirty_.x1, row_.data());
    // Depth pixels: every blank one of the row in its one all-zero form (the positions the reorder
    // wrote are spread over the whole row; a depth image reordered this way pays one pass more).
    if constexpr (operator_of<P> == Operator::depth) clear_blank_pixels(row_.data(), row_.pixel_count());
    rank_->start_frame(held_last > held_first ? Rect{held_first, 0, held_last, 1} : Rect{}, 0);
  }

  // The whole rows of the image holding the linear pixel indices [lo, hi) (empty when hi <= lo).
  Rect rows_of(std::int64_t lo, std::int64_t hi) const {
    return hi > lo ? Rect{0, lo / width_, width_, (hi - 1) / width_ + 1} : Rect{};
  }

  // After the rounds of a reordered plan: puts this rank's final piece back into the working
  // image in image order (timed as compositing of the last round), so that the gather, the kept
  // piece and the final image are as without reordering. Returns what of the working image may
  // be non-blank now.
  Rect restore_piece() {
    RankCompositor<P, W>& rank = *rank_;
    row_dirty_ = rank.dirty();
    Rect dirty = dirty_;
    if (is_empty(rank.result())) return dirty;
    Stopwatch clock;
    const Rect& range = rank.result().rect;
    const auto [lo, hi] = layout_.restore(row_, range.x0, range.x1, image_);
    dirty = unite(dirty, rows_of(lo, hi));
    if (rank.rounds() > 0) rank.stats().stages.back().t_composite += clock.lap();
    return dirty;
  }

  void run_rounds() {
    const EncodingKind kind = options_.method.encoding;
    RankCompositor<P, W>& rank = *rank_;
    for (std::size_t k = 0; k < rank.rounds(); ++k) {
      inject_fault_if_asked(comm_.rank(), static_cast<int>(k) + 1);
      const Round& round = rank.round(k);
      const int tag = kRoundTagBase + static_cast<int>(k);
      const std::size_t receives = round.receives.size(), sends = round.sends.size();
      rank.begin_round(k);
      double t_comm = 0;
      Stopwatch clock;
      for (std::size_t i = 0; i < receives; ++i) {
        ReceiveBuffer& slot = receive_slots_[i];
        receive_handles_[i] = comm_.post_receive(round.receives[i].peer, std::span(slot.data(), slot.size()), tag);
        arrived_[i] = 0;
      }
      t_comm += clock.lap();
      // Combines in plan order ("over" is not commutative) each message as soon as it and all
      // before it have arrived; later ones wait in their buffers. Returns false when a look
      // without blocking found nothing.
      std::size_t next = 0;
      const auto combine_arrived = [&](bool block) {
        clock.lap();
        const std::span<RequestHandle> pending(receive_handles_.data(), receives);
        const Communicator::Completion c = block ? comm_.wait_any(pending) : comm_.test_any(pending);
        t_comm += clock.lap();
        if (c.index == Communicator::kNoneCompleted) {
          if (block) throw std::logic_error("round lost a receive");
          return false;
        }
        arrived_[c.index] = 1;
        lengths_[c.index] = c.bytes;
        for (; next < receives && arrived_[next]; ++next)
          rank.composite_receive(k, next, std::span<const std::byte>(receive_slots_[next].data(), lengths_[next]));
        return true;
      };
      // Each send is posted as soon as it is encoded; between encodings, what has arrived is
      // combined (several sends: radix-k and direct-send).
      for (std::size_t i = 0; i < sends; ++i) {
        rank.encode_send(k, i, send_messages_[i]);
        check_length(send_messages_[i].size(), max_message_bytes(kind, round.sends[i].region, width_, sizeof(W)));
        clock.lap();
        send_handles_[i] = comm_.post_send(round.sends[i].peer, send_messages_[i], tag);
        t_comm += clock.lap();
        if (i + 1 < sends)
          while (next < receives && combine_arrived(false)) {
          }
      }
      while (next < receives) combine_arrived(true);
      clock.lap();
      comm_.wait_all(std::span(send_handles_.data(), sends));
      t_comm += clock.lap();
      rank.add_comm_time(k, t_comm);
    }
  }

  static void check_length(std::size_t length, std::size_t bound) {
    if (length > bound)
      throw std::logic_error("an encoded message of " + std::to_string(length) + " bytes exceeds the bound of " +
                             std::to_string(bound) + " bytes that receive buffers are sized for");
  }

  // Every other rank sends its piece, in the method's encoding with the compositing pixels
  // themselves (a narrow wire format would round the final image once more), to `root`, which decodes each
  // straight from its receive buffer into the working image (its own piece is already there).
  // `dirty` grows by what the root writes.
  void gather(int root, Rect& dirty) { gather_pieces(root, image_, plan_.pieces, dirty); }

  // The gather of a reordered plan: the pieces travel as ranges of the reordered row, which the
  // root decodes into its own row and then puts back into image order once (one pass over the
  // image instead of a strided encode and decode of every piece). `dirty` becomes what of the
  // working image may be non-blank.
  void gather_reordered(int root, Rect& dirty) {
    row_dirty_ = rank_->dirty();
    gather_pieces(root, row_, row_pieces_, row_dirty_);
    if (comm_.rank() != root) {
      dirty = dirty_;  // the working image is not touched
      return;
    }
    // The row now holds the final image, blank pixels included: restoring all of it leaves the
    // working image exactly that image, whatever an earlier frame left there.
    const auto [lo, hi] = layout_.restore(row_, 0, layout_.pixels(), image_);
    dirty = rows_of(lo, hi);
  }

  // The gather on `image` (the working image or the reordered row), whose ranks' final pieces
  // are `pieces`: every rank but `root` sends its piece, and the root receives each into
  // gather_buffer_ and decodes it from there into `image`. On the root, `dirty` (what of `image`
  // may be non-blank) is first cleared in the other pieces, then grows by what is decoded.
  void gather_pieces(int root, Image<P>& image, const std::vector<Region>& pieces, Rect& dirty) {
    const EncodingKind kind = options_.method.encoding;
    const int ranks = comm_.size(), me = comm_.rank();
    const std::int64_t w = image.width();
    if (me != root) {
      const Region& piece = pieces[static_cast<std::size_t>(me)];
      std::span<const std::byte> message;
      if (kind == EncodingKind::full && piece.stride == 1 &&
          ((piece.rect.x0 == 0 && piece.rect.x1 == w) || piece.rect.height() <= 1)) {
        // The piece is one run of memory: it travels from the image itself.
        const P* first = image.data() + piece.rect.y0 * w + piece.rect.x0;
        message = std::as_bytes(std::span(first, static_cast<std::size_t>(piece.rect.area())));
      } else {
        piece_message_.clear();
        encode<P>(kind, image, piece, rank_->bounds(), piece_message_);
        message = piece_message_;
      }
      RequestHandle h = comm_.post_send(root, message, kGatherTag);
      comm_.wait_all(std::span(&h, 1));
      return;
    }
    for (int r = 0; r < ranks; ++r) {
      if (r == root) continue;
      const auto at = gather_offsets_[static_cast<std::size_t>(r)];
      const auto n = gather_offsets_[static_cast<std::size_t>(r) + 1] - at;
      gather_handles_[static_cast<std::size_t>(r)] = comm_.post_receive(r, std::span(gather_buffer_.data() + at, n), kGatherTag);
    }
    // The sparse encodings leave blank pixels unwritten: clear, while the pieces travel, what the
    // root's own work may have left non-blank in the other pieces.
    if (kind != EncodingKind::full && !dirty.empty())
      for (int r = 0; r < ranks; ++r)
        if (r != root)
          for_each_span(pieces[static_cast<std::size_t>(r)], dirty, w, [&](const Span& s) { clear_span(image.data(), s); });
    for (;;) {
      const Communicator::Completion c = comm_.wait_any(gather_handles_);
      if (c.index == Communicator::kNoneCompleted) break;
      const std::span<const std::byte> message(gather_buffer_.data() + gather_offsets_[c.index], c.bytes);
      Decoded d;
      try {
        d = decode<P>(kind, message, image, pieces[c.index], Combine::replace);
      } catch (const WireError& e) {
        throw WireError("gather: piece from rank " + std::to_string(c.index) + ": " + e.what());
      }
      dirty = unite(dirty, d.bounds);
    }
  }

  // Every rank's statistics to the root, into reused records.
  void gather_stats(int root) {
    const int ranks = comm_.size(), me = comm_.rank();
    serialize_into(rank_->stats(), my_record_);
    const std::size_t n = my_record_.size();
    if (me != root) {
      RequestHandle h = comm_.post_send(root, std::as_bytes(std::span(my_record_)), kStatsTag);
      comm_.wait_all(std::span(&h, 1));
      return;
    }
    for (int r = 0; r < ranks; ++r) {
      double* record = all_records_.data() + static_cast<std::size_t>(r) * n;
      if (r == me) std::copy(my_record_.begin(), my_record_.end(), record);
      else
        stats_handles_[static_cast<std::size_t>(r)] =
            comm_.post_receive(r, std::as_writable_bytes(std::span(record, n)), kStatsTag);
    }
    comm_.wait_all(stats_handles_);
    for (int r = 0; r < ranks; ++r)
      deserialize_into(std::span<const double>(all_records_.data() + static_cast<std::size_t>(r) * n, n),
                       all_[static_cast<std::size_t>(r)]);
  }

  Communicator& comm_;
  std::int64_t width_, height_;
  CompositeOptions options_;
  std::vector<int> order_, scratch_order_;
  RankPlan plan_;
  Image<P> image_;
  Rect dirty_;  // holds every pixel of image_ that may be non-blank
  std::optional<RankCompositor<P, W>> rank_;
  // A reordered plan (runs_reordered): the rounds run on row_, the subimage reordered by
  // layout_, with row_plan_, plan_.plan's regions as ranges of row_.
  bool reordered_ = false;
  InterleavedLayout layout_;
  Image<P> row_;
  Plan row_plan_;
  std::vector<Region> row_pieces_;  // every rank's final piece as a range of row_
  Rect row_dirty_;  // holds every pixel of row_ that may be non-blank

  std::vector<ReceiveBuffer> receive_slots_;  // receive i of a round lands in slot i
  std::vector<Bytes> send_messages_;          // send i of a round is encoded into message i
  std::vector<RequestHandle> receive_handles_, send_handles_;
  std::vector<char> arrived_;
  std::vector<std::size_t> lengths_;

  ReceiveBuffer gather_buffer_;             // root: every other rank's piece
  std::vector<std::size_t> gather_offsets_;  // rank r's piece at [offsets[r], offsets[r + 1])
  std::vector<RequestHandle> gather_handles_;
  Bytes piece_message_;

  std::vector<double> my_record_, all_records_;
  std::vector<RequestHandle> stats_handles_;
  std::vector<RankStats> all_;
  CompositeFrame<P> frame_;
};

// The reference method, behind the same interface: composites on rank 0 with serial_composite
// (not allocation-free; it is the reference).
template <class P>
class SerialEngine final : public FrameEngine<P> {
 public:
  SerialEngine(Communicator& comm, std::int64_t width, std::int64_t height, CompositeOptions options)
      : comm_(comm), width_(width), height_(height), options_(std::move(options)) {
    resolve_order_into(options_.order, comm_.size(), order_);
    check_order(order_, comm_.size());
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
    frame_.piece = comm_.rank() == 0 ? whole_image(width_, height_) : Region{};
    frame_.stats = result.stats;
    frame_.stats.t_frame = t_frame;
    frame_.all = result.all;
    for (RankStats& r : frame_.all) r.t_frame = t_frame;
    frame_.summary = result.summary;
    frame_.summary.t_frame = comm_.rank() == 0 ? t_frame : 0;
    frame_.t_frame = frame_.summary.t_frame;
    return frame_;
  }

  Image<P> release_image() override { return std::move(image_); }

 private:
  Communicator& comm_;
  std::int64_t width_, height_;
  CompositeOptions options_;
  std::vector<int> order_;
  Image<P> image_;
  CompositeFrame<P> frame_;
};

}  // namespace

ScheduleOptions schedule_options(const CompositeOptions& options) {
  return ScheduleOptions{options.method.schedule, options.remainder, options.radix};
}

namespace {

// The order of `options` (the identity when empty), after the checks every plan needs.
std::vector<int> checked_order(const CompositeOptions& options, int ranks, PixelFormat format) {
  check_operator(options.op, format);
  visit_format(format, [&](auto pixel) { visit_wire<decltype(pixel)>(options.wire, [](auto) {}); });
  std::vector<int> order = options.order;
  if (order.empty()) {
    order.resize(static_cast<std::size_t>(ranks));
    std::iota(order.begin(), order.end(), 0);
  }
  positions_of(order, ranks);  // throws unless a permutation
  return order;
}

}  // namespace

Plan plan_for(const CompositeOptions& options, int ranks, int rank, std::int64_t width, std::int64_t height,
              PixelFormat format) {
  return make_plan(schedule_options(options), width, height, checked_order(options, ranks, format), rank);
}

std::vector<Plan> plans_for(const CompositeOptions& options, int ranks, std::int64_t width, std::int64_t height,
                            PixelFormat format) {
  return make_plans(schedule_options(options), width, height, checked_order(options, ranks, format));
}

std::size_t max_message_bytes(EncodingKind encoding, const Region& region, std::int64_t image_width,
                              std::size_t wire_pixel_bytes) {
  constexpr std::size_t kHeaderRoom = 64;
  const auto n = static_cast<std::size_t>(pixel_count(region, image_width));
  const std::size_t pixels = n * wire_pixel_bytes;
  switch (encoding) {
    case EncodingKind::full: return pixels;
    case EncodingKind::rect: return kHeaderRoom + pixels;
    case EncodingKind::run_length:
    case EncodingKind::rect_run_length:
    case EncodingKind::adaptive:
      // At most n + 1 runs of 2 bytes, and 4 bytes more for each run split at 65535.
      return kHeaderRoom + pixels + 2 * (n + 1) + 4 * (n / 65535 + 1);
    case EncodingKind::count: break;
  }
  return kHeaderRoom + pixels;
}

template <class P>
Compositor<P>::Compositor(Communicator& comm, std::int64_t width, std::int64_t height, CompositeOptions options) {
  if (width < 0 || height < 0) throw std::invalid_argument("image size must not be negative");
  if (options.method.serial) {
    engine_ = std::make_unique<SerialEngine<P>>(comm, width, height, std::move(options));
    return;
  }
  plan_for(options, comm.size(), comm.rank(), width, height, FormatOf<P>::value);  // the checks, before any buffer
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
Image<P> Compositor<P>::release_image() {
  return engine_->release_image();
}

template <class P>
CompositeResult<P> composite(Communicator& comm, Image<P> local, const CompositeOptions& options) {
  check_operator(options.op, FormatOf<P>::value);
  if (options.method.serial) {
    if constexpr (operator_of<P> == Operator::depth) clear_blank_pixels(local.data(), local.pixel_count());
    std::vector<int> order;
    resolve_order_into(options.order, comm.size(), order);
    check_order(order, comm.size());
    return serial_composite(comm, std::move(local), order);
  }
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
template class Compositor<RGBAZ32>;

template CompositeResult<GA64> composite(Communicator&, Image<GA64>, const CompositeOptions&);
template CompositeResult<RGBA32> composite(Communicator&, Image<RGBA32>, const CompositeOptions&);
template CompositeResult<GA32> composite(Communicator&, Image<GA32>, const CompositeOptions&);
template CompositeResult<RGBA8> composite(Communicator&, Image<RGBA8>, const CompositeOptions&);
template CompositeResult<RGBAZ32> composite(Communicator&, Image<RGBAZ32>, const CompositeOptions&);

}  // namespace sortlast
