// The frame: icetDrawFrame and icetCompositeImage.
//
// A frame runs as IceT's sequential strategy does, tile by tile: every rank gets its pixels of the
// tile (it renders them through the draw callback, or takes them from the pre-rendered buffers),
// and sortlast's compositor composites every rank's pixels onto the tile's display rank, in the
// composite order (blend) or by depth (z-buffer). What the draw callback is given — projection,
// modelview, background, readback viewport, the buffer to render into — follows IceT's four cases
// (geometry outside the tile, inside it, too large for a floating viewport, in a floating
// viewport), with IceT's arithmetic, so that the client renders exactly the pixels it renders for
// IceT. Only the rank's contained pixels enter the compositor; the rest of the tile is blank, and
// a pixel IceT would not count (alpha 0 in blend mode, depth 1 in z-buffer mode) is made blank.
//
// Every check that could fail on one rank alone is made before anything is sent, and the ranks
// agree on it through the client's communicator: a frame that cannot go well fails on every rank
// with the same IceT error, and no rank is left waiting.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "icet/compositing.hpp"
#include "icet/context.hpp"
#include "icet/image.hpp"
#include "icet/tiles.hpp"
#include "icet/timing.hpp"

namespace sortlast::icet {
namespace {

using sortlast::api::Frame;

// The client's own buffers of icetCompositeImage.
struct Prerendered {
  const void* color = nullptr;
  const void* depth = nullptr;
};

// What the state says this frame does, read once at its start.
struct Plan {
  IceTEnum mode = ICET_COMPOSITE_MODE_Z_BUFFER, color = ICET_IMAGE_COLOR_NONE, depth = ICET_IMAGE_DEPTH_NONE;
  Layout layout = Layout::rgba8;
  int rank = 0, tiles = 0;
  std::vector<Viewport> tile;
  std::vector<int> display;
  bool collect = true, one_buffer = true, floating = true, empty_images = false;
  std::vector<int> order;  // front to back; empty: rank order
  MethodChoice method;
  std::vector<double> background;  // composited behind the result (blend with a coloured background)
  std::array<IceTFloat, 4> blank_color{};  // what a pixel without a fragment shows (z-buffer)
  IceTUInt blank_word = 0;
};

// IceT's 8-bit form of a colour: each channel times 255, truncated.
IceTUInt color_word(const IceTFloat* c) {
  IceTUInt word = 0;
  auto* bytes = reinterpret_cast<IceTUByte*>(&word);
  for (int i = 0; i < 4; ++i) bytes[i] = static_cast<IceTUByte>(255 * c[i]);
  return word;
}

void use_matrices(State& s, const IceTDouble* projection, const IceTDouble* modelview, const char* fn) {
  const Matrix id = identity();
  if (projection != nullptr && modelview != nullptr) {
    s.set_doubles(ICET_PROJECTION_MATRIX, std::span<const IceTDouble>(projection, 16));
    s.set_doubles(ICET_MODELVIEW_MATRIX, std::span<const IceTDouble>(modelview, 16));
    return;
  }
  s.set_doubles(ICET_PROJECTION_MATRIX, projection ? std::span<const IceTDouble>(projection, 16) : std::span(id));
  s.set_doubles(ICET_MODELVIEW_MATRIX, modelview ? std::span<const IceTDouble>(modelview, 16) : std::span(id));
  if (projection != nullptr || modelview != nullptr)
    warning(ICET_INVALID_VALUE, fn, "a projection matrix without a modelview matrix, or the reverse");
  if (s.integer(ICET_NUM_BOUNDING_VERTS) != 0) {
    warning(ICET_INVALID_VALUE, fn,
            "geometry bounds were given but no matrices to project them: the bounds are cleared "
            "(icetBoundingVertices(0, ICET_VOID, 0, 0, NULL) avoids this)");
    s.set_doubles(ICET_GEOMETRY_BOUNDS, {});
    s.set_integer(ICET_NUM_BOUNDING_VERTS, 0);
  }
}

// The background as IceT keeps it for a frame: in blend mode the ranks composite over transparent
// black, and the true background goes behind the result when it is not transparent black and
// ICET_CORRECT_COLORED_BACKGROUND is on.
void use_background(State& s, const IceTFloat* given) {
  static const IceTFloat black[4] = {0, 0, 0, 0};
  const IceTFloat* bg = given ? given : black;
  const IceTUInt word = color_word(bg);
  s.set_floats(ICET_TRUE_BACKGROUND_COLOR, std::span<const IceTFloat>(bg, 4));
  s.set_integer(ICET_TRUE_BACKGROUND_COLOR_WORD, static_cast<IceTInt>(word));
  if (static_cast<IceTEnum>(s.integer(ICET_COMPOSITE_MODE)) == ICET_COMPOSITE_MODE_BLEND) {
    s.set_floats(ICET_BACKGROUND_COLOR, black);
    s.set_integer(ICET_BACKGROUND_COLOR_WORD, 0);
    s.set_boolean(ICET_NEED_BACKGROUND_CORRECTION, word != 0 && s.boolean(ICET_CORRECT_COLORED_BACKGROUND));
  } else {
    s.set_floats(ICET_BACKGROUND_COLOR, std::span<const IceTFloat>(bg, 4));
    s.set_integer(ICET_BACKGROUND_COLOR_WORD, static_cast<IceTInt>(word));
    s.set_boolean(ICET_NEED_BACKGROUND_CORRECTION, false);
  }
}

// Reads the frame's plan from the state; the reason a frame cannot be drawn goes to `problem`
// (with its IceT error in `type`).
Plan plan_frame(const IceTContext ctx, const State& s, bool prerendered, std::string& problem, IceTEnum& type) {
  Plan p;
  p.mode = static_cast<IceTEnum>(s.integer(ICET_COMPOSITE_MODE));
  p.color = static_cast<IceTEnum>(s.integer(ICET_COLOR_FORMAT));
  p.depth = static_cast<IceTEnum>(s.integer(ICET_DEPTH_FORMAT));
  p.rank = s.integer(ICET_RANK);
  p.tiles = s.integer(ICET_NUM_TILES);
  for (int t = 0; t < p.tiles; ++t) p.tile.push_back(tile_viewport(s, t));
  for (IceTInt d : s.integers(ICET_DISPLAY_NODES)) p.display.push_back(d);
  p.collect = s.boolean(ICET_COLLECT_IMAGES);
  p.one_buffer = s.boolean(ICET_COMPOSITE_ONE_BUFFER);
  p.floating = s.boolean(ICET_FLOATING_VIEWPORT);
  p.empty_images = s.boolean(ICET_RENDER_EMPTY_IMAGES);
  if (s.boolean(ICET_ORDERED_COMPOSITE))
    for (IceTInt r : s.integers(ICET_COMPOSITE_ORDER)) p.order.push_back(r);
  const auto strategy = static_cast<IceTEnum>(s.integer(ICET_STRATEGY));
  p.method = method_for(static_cast<IceTEnum>(s.integer(ICET_SINGLE_IMAGE_STRATEGY)));
  const auto bg = s.integers(ICET_TRUE_BACKGROUND_COLOR_WORD);
  p.layout = layout_of(p.mode, p.color, p.depth, problem);
  if (!problem.empty()) {
    type = ICET_INVALID_VALUE;
    return p;
  }
  if (s.boolean(ICET_NEED_BACKGROUND_CORRECTION)) {
    IceTFloat true_bg[4];
    icetGetFloatv(ICET_TRUE_BACKGROUND_COLOR, true_bg);
    const IceTUInt word = static_cast<IceTUInt>(bg.empty() ? 0 : bg[0]);
    for (int c = 0; c < 4; ++c)  // 8-bit images take IceT's truncated byte of each channel
      p.background.push_back(p.layout == Layout::rgba8 ? ((word >> (8 * c)) & 0xFFu) / 255.0 : true_bg[c]);
  }
  icetGetFloatv(ICET_BACKGROUND_COLOR, p.blank_color.data());
  p.blank_word = static_cast<IceTUInt>(s.integer(ICET_BACKGROUND_COLOR_WORD));

  type = ICET_INVALID_OPERATION;
  if (ctx->mpi == MPI_COMM_NULL) problem = ctx->mpi_problem;
  else if (strategy == kStrategyUndefined) problem = "no strategy set; call icetStrategy";
  else if (p.tiles < 1) problem = "no tiles; call icetAddTile";
  else if (!prerendered && s.pointer(ICET_DRAW_FUNCTION) == nullptr) problem = "drawing function not set; call icetDrawCallback";
  if (!problem.empty()) return p;
  const IceTInt physical_width = s.integer(ICET_PHYSICAL_RENDER_WIDTH);
  const IceTInt physical_height = s.integer(ICET_PHYSICAL_RENDER_HEIGHT);
  if (!prerendered && (physical_width < s.integer(ICET_TILE_MAX_WIDTH) || physical_height < s.integer(ICET_TILE_MAX_HEIGHT))) {
    type = ICET_INVALID_VALUE;
    problem = "the physical render size " + std::to_string(physical_width) + "x" + std::to_string(physical_height) +
              " is smaller than the largest tile";
  }
  return p;
}

// A 64-bit FNV-1a hash of what every rank must share for the frame's collective calls.
std::uint64_t plan_hash(const Plan& p) {
  std::uint64_t h = 1469598103934665603ull;
  auto add = [&](const void* data, std::size_t n) {
    const auto* b = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 1099511628211ull;
  };
  auto add_value = [&](auto v) { add(&v, sizeof v); };
  add_value(static_cast<int>(p.layout));
  add_value(p.tiles);
  for (const Viewport& v : p.tile) add(&v, sizeof v);
  for (int d : p.display) add_value(d);
  add_value(p.collect);
  for (int r : p.order) add_value(r);
  add(p.method.method.data(), p.method.method.size());
  add(p.method.remainder.data(), p.method.remainder.size());
  for (double b : p.background) add_value(b);
  return h;
}

// The frame's opening agreement: true on every rank when no rank has a problem and every rank
// plans the same frame; otherwise the same IceT error on every rank, naming the first rank at
// fault, and false.
bool agree(IceTContext ctx, const std::string& problem, IceTEnum type, std::uint64_t hash, const char* fn) {
  IceTCommunicator c = ctx->communicator;
  const int n = c->Comm_size(c);
  const IceTInt mine[3] = {problem.empty() ? 0 : static_cast<IceTInt>(type), static_cast<IceTInt>(hash >> 32),
                           static_cast<IceTInt>(hash & 0xFFFFFFFFu)};
  std::vector<IceTInt> all(static_cast<std::size_t>(n) * 3);
  c->Allgather(c, mine, 3, ICET_INT, all.data());
  int failing = -1;
  bool differ = false;
  for (int r = 0; r < n; ++r) {
    const IceTInt* row = &all[static_cast<std::size_t>(r) * 3];
    if (row[0] != 0 && failing < 0) failing = r;
    differ = differ || row[1] != all[1] || row[2] != all[2];
  }
  if (failing < 0 && !differ) return true;
  if (failing >= 0) {
    constexpr std::size_t kLength = 240;
    std::array<char, kLength> text{};
    std::copy_n(problem.begin(), std::min(problem.size(), kLength - 1), text.begin());
    std::vector<char> texts(static_cast<std::size_t>(n) * kLength);
    c->Allgather(c, text.data(), static_cast<int>(kLength), ICET_BYTE, texts.data());
    const std::string reason(&texts[static_cast<std::size_t>(failing) * kLength]);
    error(static_cast<IceTEnum>(all[static_cast<std::size_t>(failing) * 3]), fn,
          n > 1 ? "rank " + std::to_string(failing) + ": " + reason : reason);
  } else {
    error(ICET_INVALID_VALUE, fn,
          "the ranks' IceT states differ (tiles, formats, mode, strategy, background, collection or composite "
          "order); IceT needs the same on every rank");
  }
  return false;
}

// The rows [y0, y1) of a tile that one rank keeps when images are not collected.
struct Band {
  std::int64_t y0 = 0, y1 = 0;
};

// Rank r's band of a tile `h` rows high shared by `ranks` ranks: rows [r h / ranks,
// (r + 1) h / ranks), so that the bands cover the tile in rank order.
Band band_of(int r, int ranks, std::int64_t h) { return Band{h * r / ranks, h * (r + 1) / ranks}; }

// Calls f(i) for each pixel index i of `region`, in a tile `w` pixels wide, that lies in `rows`,
// row by row: the order in which both ends of the band exchange list a region's pixels.
template <class F>
void for_each_in_rows(const sortlast::api::Region& region, std::int64_t w, Band rows, F&& f) {
  for (std::int64_t y = std::max(region.y0, rows.y0); y < std::min(region.y1, rows.y1); ++y) {
    if (region.rows && region.stride > 1 && (y - region.phase) % region.stride != 0) continue;
    for (std::int64_t x = region.x0; x < region.x1; ++x) {
      const std::int64_t i = y * w + x;
      if (!region.rows && region.stride > 1 && (i - region.phase) % region.stride != 0) continue;
      f(i);
    }
  }
}

// Byte counts and offsets of one side of an MPI_Alltoallv, one of each per rank.
struct Displacements {
  std::vector<int> counts, offsets;
};

// This rank's pixels of `frame` (its region of a `w` x `h` tile, `pixel` bytes each) grouped by the
// band of each of `ranks` ranks, in rank order; `send` gets each group's byte count and offset.
std::vector<std::byte> pack_by_band(const Frame& frame, std::int64_t w, std::int64_t h, int ranks, std::size_t pixel,
                                    Displacements& send) {
  send.counts.assign(static_cast<std::size_t>(ranks), 0);
  send.offsets.assign(static_cast<std::size_t>(ranks), 0);
  std::vector<std::byte> sending;
  const auto* from = frame.pixels.data();
  for (int r = 0; r < ranks; ++r) {
    send.offsets[static_cast<std::size_t>(r)] = static_cast<int>(sending.size());
    for_each_in_rows(frame.region, w, band_of(r, ranks, h), [&](std::int64_t i) {
      sending.insert(sending.end(), from + static_cast<std::size_t>(i) * pixel, from + static_cast<std::size_t>(i + 1) * pixel);
    });
    send.counts[static_cast<std::size_t>(r)] = static_cast<int>(sending.size()) - send.offsets[static_cast<std::size_t>(r)];
  }
  return sending;
}

// What each rank sends for the band `mine`, given every rank's region of a tile `w` pixels wide and
// `pixel` bytes a pixel: its byte count and offset go to `recv`; returns the total bytes.
std::size_t band_displacements(const std::vector<sortlast::api::Region>& regions, std::int64_t w, Band mine,
                               std::size_t pixel, Displacements& recv) {
  recv.counts.assign(regions.size(), 0);
  recv.offsets.assign(regions.size(), 0);
  std::size_t total = 0;
  for (std::size_t r = 0; r < regions.size(); ++r) {
    std::size_t count = 0;
    for_each_in_rows(regions[r], w, mine, [&](std::int64_t) { ++count; });
    recv.offsets[r] = static_cast<int>(total);
    recv.counts[r] = static_cast<int>(count * pixel);
    total += count * pixel;
  }
  return total;
}

// Writes `received`, laid out by `recv` in rank order, into `band` (a tile `w` pixels wide of
// `pixel`-byte pixels) at each sender's pixels of its region in rows `mine`.
void scatter_into_band(const std::vector<sortlast::api::Region>& regions, std::int64_t w, Band mine, std::size_t pixel,
                       const Displacements& recv, const std::byte* received, std::byte* band) {
  for (std::size_t r = 0; r < regions.size(); ++r) {
    const std::byte* in = received + recv.offsets[r];
    for_each_in_rows(regions[r], w, mine, [&](std::int64_t i) {
      std::memcpy(band + static_cast<std::size_t>(i) * pixel, in, pixel);
      in += pixel;
    });
  }
}

// Where this rank's pixels of a tile are: `screen` in `source` holds the tile's `target`.
struct TilePixels {
  const Image* source = nullptr;  // null: the rank has nothing in this tile
  Viewport screen, target;
};

// One frame's rendering and compositing, tile by tile.
class FrameRun {
 public:
  FrameRun(IceTContext ctx, const Plan& plan, const Containment& contained, const Prerendered* pre)
      : ctx_(ctx), s_(ctx->state), plan_(plan), contained_(contained), pre_(pre), c_(*ctx->compositing) {}

  // Composites every tile; returns the image of the tile this rank displays (null when none).
  IceTImage run() {
    IceTImage mine = icetImageNull();
    bool distributed = !plan_.collect;
    if (distributed && plan_.tiles > 1) {
      warning(ICET_INVALID_OPERATION, "icetDrawFrame", "images are collected when there is more than one tile");
      distributed = false;
    }
    for (int t = 0; t < plan_.tiles; ++t) {
      const TilePixels pixels = pixels_of(t);
      const Viewport& tile = plan_.tile[static_cast<std::size_t>(t)];
      const int display = plan_.display[static_cast<std::size_t>(t)];
      if (plan_.layout == Layout::empty) {
        if (display == plan_.rank) mine = no_data(tile);
        continue;
      }
      // Making the compositor's input reads the render buffer once, as IceT's compression of it
      // does: timed with the compression, inside ICET_COMPOSITE_TIME (IceT's sequential strategy
      // times no buffer read either).
      const double read_start = wall_time();
      const void* input = input_of(pixels, tile);
      add_time(s_, ICET_COMPRESS_TIME, wall_time() - read_start);

      Compositing::Key key{tile.width, tile.height, plan_.layout, plan_.method.method, plan_.method.remainder,
                           plan_.background};
      sortlast::api::Compositor& compositor = c_.compositor(ctx_->mpi, key);
      const Frame frame = compositor.composite(input, plan_.order, {display, distributed});
      record(compositor.stats());
      if (distributed) {
        mine = keep_piece(frame, tile, t);
      } else if (display == plan_.rank) {
        mine = output(frame, tile, plan_.tiles == 1);
      }
    }
    return mine;
  }

 private:
  // This rank's pixels of tile t: rendered through the callback (IceT's four cases), or its part
  // of the pre-rendered image.
  TilePixels pixels_of(int t) {
    const Viewport tile = plan_.tile[static_cast<std::size_t>(t)];
    const Viewport c = contained_.contained;
    TilePixels out;
    if (pre_ != nullptr) {
      out.screen = intersect(tile, c);
      out.target = {out.screen.x - tile.x, out.screen.y - tile.y, out.screen.width, out.screen.height};
      if (!out.screen.empty()) {
        const Viewport g = global_viewport(s_);
        c_.render_buffer.borrow(g.width, g.height, plan_.color, const_cast<void*>(pre_->color), plan_.depth,
                                static_cast<float*>(const_cast<void*>(pre_->depth)));
        out.source = &c_.render_buffer;
      }
      return out;
    }
    const IceTInt pw = s_.integer(ICET_PHYSICAL_RENDER_WIDTH), ph = s_.integer(ICET_PHYSICAL_RENDER_HEIGHT);
    Matrix projection{};
    Viewport readback;
    if (!contained_.tiles[static_cast<std::size_t>(t)] || c.x + c.width < tile.x || c.y + c.height < tile.y ||
        c.x > tile.x + tile.width || c.y > tile.y + tile.height) {
      // Case 0: nothing of this rank's geometry in the tile.
      if (!plan_.empty_images) return out;
      projection = tile_projection(s_, t);  // rendered for the renderer's sake, and ignored
      floating_rendered_ = false;          // the render buffer no longer holds a floating viewport
      draw(projection, readback);
      return out;
    }
    if (c.x >= tile.x && c.y >= tile.y && c.x + c.width <= tile.x + tile.width && c.y + c.height <= tile.y + tile.height) {
      // Case 1: the geometry lies inside the tile.
      projection = tile_projection(s_, t);
      set_rendered_viewport(tile);
      out.screen = out.target = {c.x - tile.x, c.y - tile.y, c.width, c.height};
      readback = out.screen;
    } else if (!plan_.floating || c.width > pw || c.height > ph) {
      // Case 2: the tile as it is, where the geometry overlaps it.
      projection = tile_projection(s_, t);
      set_rendered_viewport(tile);
      Viewport v;
      if (c.x <= tile.x) v.x = 0, v.width = std::min(tile.width, c.x + c.width - tile.x);
      else v.x = c.x - tile.x, v.width = std::min(c.width, tile.x + tile.width - c.x);
      if (c.y <= tile.y) v.y = 0, v.height = std::min(tile.height, c.y + c.height - tile.y);
      else v.y = c.y - tile.y, v.height = std::min(c.height, tile.y + tile.height - c.y);
      out.screen = out.target = readback = v;
    } else {
      // Case 3: a floating viewport, rendered once per frame for every tile it overlaps.
      const Viewport rendered{c.x, c.y, pw, ph};
      readback = {0, 0, c.width, c.height};
      floating_span(c.x, c.width, tile.x, tile.width, out.screen.x, out.target.x, out.screen.width);
      floating_span(c.y, c.height, tile.y, tile.height, out.screen.y, out.target.y, out.screen.height);
      out.target.width = out.screen.width;
      out.target.height = out.screen.height;
      out.source = &c_.render_buffer;
      if (floating_rendered_) return out;
      floating_rendered_ = true;
      set_rendered_viewport(rendered);
      projection = multiply(viewport_projection(global_viewport(s_), rendered.x, rendered.y, rendered.width, rendered.height),
                            matrix_of(s_, ICET_PROJECTION_MATRIX));
      draw(projection, readback);
      return out;
    }
    floating_rendered_ = false;  // the render buffer now holds a tile, not the floating viewport
    draw(projection, readback);
    out.source = &c_.render_buffer;
    return out;
  }

  // One axis of a floating viewport's part of a tile, from the contained extent [c, c + cn) and
  // the tile's [t, t + tn): where it starts in the render buffer (screen) and in the tile
  // (target), and its length.
  static void floating_span(IceTInt c, IceTInt cn, IceTInt t, IceTInt tn, IceTInt& screen, IceTInt& target,
                            IceTInt& n) {
    if (c < t) {
      screen = t - c;
      n = std::min(cn - screen, tn);
      target = 0;
    } else {
      target = c - t;
      n = std::min(tn - target, cn);
      screen = 0;
    }
  }

  void set_rendered_viewport(const Viewport& v) {
    const IceTInt values[4] = {v.x, v.y, v.width, v.height};
    s_.set_integers(ICET_RENDERED_VIEWPORT, values);
  }

  // Calls the draw callback into the render buffer (the physical render size, the state's formats).
  void draw(const Matrix& projection, const Viewport& readback) {
    const IceTInt pw = s_.integer(ICET_PHYSICAL_RENDER_WIDTH), ph = s_.integer(ICET_PHYSICAL_RENDER_HEIGHT);
    c_.render_buffer.resize(pw, ph, plan_.color, plan_.depth);
    const Matrix modelview = matrix_of(s_, ICET_MODELVIEW_MATRIX);
    IceTFloat background[4];
    icetGetFloatv(ICET_BACKGROUND_COLOR, background);
    const IceTInt viewport[4] = {readback.x, readback.y, readback.width, readback.height};
    auto callback = reinterpret_cast<IceTDrawCallbackType>(const_cast<void*>(s_.pointer(ICET_DRAW_FUNCTION)));
    const double start = wall_time();
    callback(projection.data(), modelview.data(), background, viewport, c_.render_buffer.handle());
    add_time(s_, ICET_RENDER_TIME, wall_time() - start);
  }

  // The compositor's input for a tile: the rank's pixels at their place in a tile-sized image of
  // the layout's pixels, blank elsewhere. In place in the render buffer when it is the tile's
  // size and holds the pixels where they go; copied otherwise.
  const void* input_of(const TilePixels& p, const Viewport& tile) {
    const std::size_t n = static_cast<std::size_t>(tile.width) * static_cast<std::size_t>(tile.height);
    if (plan_.layout == Layout::rgbaz32) {
      c_.depth_scratch.resize(n * 5);
      interleave(p, tile, c_.depth_scratch.data());
      return c_.depth_scratch.data();
    }
    const std::size_t bytes = color_bytes(plan_.color);
    const bool in_place = p.source == &c_.render_buffer && pre_ == nullptr && p.source->width() == tile.width &&
                          p.source->height() == tile.height && p.screen.x == p.target.x && p.screen.y == p.target.y;
    std::byte* out;
    if (in_place) {
      out = static_cast<std::byte*>(p.source->color());
    } else {
      c_.tile_input.resize(tile.width, tile.height, plan_.color, ICET_IMAGE_DEPTH_NONE);
      out = static_cast<std::byte*>(c_.tile_input.color());
      if (p.source != nullptr && !p.target.empty()) {
        const auto* from = static_cast<const std::byte*>(p.source->color());
        const auto row = static_cast<std::size_t>(p.target.width) * bytes;
        for (IceTInt y = 0; y < p.target.height; ++y)
          std::memcpy(out + (static_cast<std::size_t>(p.target.y + y) * static_cast<std::size_t>(tile.width) +
                             static_cast<std::size_t>(p.target.x)) * bytes,
                      from + (static_cast<std::size_t>(p.screen.y + y) * static_cast<std::size_t>(p.source->width()) +
                              static_cast<std::size_t>(p.screen.x)) * bytes,
                      row);
      }
    }
    const Viewport valid = p.source != nullptr ? p.target : Viewport{};
    clear_around(out, bytes, tile, valid);
    if (plan_.layout == Layout::rgba8) blank_transparent(reinterpret_cast<IceTUInt*>(out), tile, valid);
    else blank_transparent(reinterpret_cast<IceTFloat*>(out), tile, valid);
    return out;
  }

  // Zeroes every pixel of the tile-sized image outside `valid`.
  static void clear_around(std::byte* image, std::size_t bytes, const Viewport& tile, const Viewport& valid) {
    const auto w = static_cast<std::size_t>(tile.width);
    if (valid.empty()) {
      std::memset(image, 0, w * static_cast<std::size_t>(tile.height) * bytes);
      return;
    }
    std::memset(image, 0, static_cast<std::size_t>(valid.y) * w * bytes);
    const auto top = static_cast<std::size_t>(valid.y + valid.height);
    std::memset(image + top * w * bytes, 0, (static_cast<std::size_t>(tile.height) - top) * w * bytes);
    const auto left = static_cast<std::size_t>(valid.x) * bytes;
    const auto right_start = static_cast<std::size_t>(valid.x + valid.width) * bytes;
    for (auto y = static_cast<std::size_t>(valid.y); y < top; ++y) {
      std::byte* row = image + y * w * bytes;
      std::memset(row, 0, left);
      std::memset(row + right_start, 0, w * bytes - right_start);
    }
  }

  // Blend mode: IceT counts a pixel only where its alpha is not 0; sortlast composites every
  // pixel that is not all zero. Those with alpha 0 are made all zero.
  static void blank_transparent(IceTUInt* image, const Viewport& tile, const Viewport& valid) {
    for (IceTInt y = valid.y; y < valid.y + valid.height; ++y) {
      IceTUInt* row = image + static_cast<std::size_t>(y) * static_cast<std::size_t>(tile.width);
      for (IceTInt x = valid.x; x < valid.x + valid.width; ++x) {
        IceTUInt& px = row[x];
        px = (reinterpret_cast<const IceTUByte*>(&px)[3] == 0) ? 0u : px;
      }
    }
  }
  static void blank_transparent(IceTFloat* image, const Viewport& tile, const Viewport& valid) {
    for (IceTInt y = valid.y; y < valid.y + valid.height; ++y) {
      IceTFloat* row = image + static_cast<std::size_t>(y) * static_cast<std::size_t>(tile.width) * 4;
      for (IceTInt x = valid.x; x < valid.x + valid.width; ++x) {
        IceTFloat* px = row + 4 * x;
        if (px[3] == 0.0f) px[0] = px[1] = px[2] = px[3] = 0.0f;
      }
    }
  }

  // Z-buffer mode: the tile as (r, g, b, a, depth) floats. A pixel whose depth is 1 (the far
  // plane) or more is no fragment, as in IceT: it becomes blank, (0, 0, 0, 0, +inf).
  void interleave(const TilePixels& p, const Viewport& tile, float* out) const {
    const std::size_t n = static_cast<std::size_t>(tile.width) * static_cast<std::size_t>(tile.height);
    constexpr float inf = INFINITY;
    for (std::size_t i = 0; i < n; ++i) {
      float* px = out + 5 * i;
      px[0] = px[1] = px[2] = px[3] = 0.0f;
      px[4] = inf;
    }
    if (p.source == nullptr || p.target.empty()) return;
    const float* depth = p.source->depth();
    const void* color = p.source->color();
    const auto sw = static_cast<std::size_t>(p.source->width());
    for (IceTInt y = 0; y < p.target.height; ++y)
      for (IceTInt x = 0; x < p.target.width; ++x) {
        const std::size_t from = static_cast<std::size_t>(p.screen.y + y) * sw + static_cast<std::size_t>(p.screen.x + x);
        const std::size_t to = static_cast<std::size_t>(p.target.y + y) * static_cast<std::size_t>(tile.width) +
                               static_cast<std::size_t>(p.target.x + x);
        const float z = depth[from];
        if (!(z < 1.0f)) continue;
        float* px = out + 5 * to;
        switch (plan_.color) {
          case ICET_IMAGE_COLOR_RGBA_UBYTE: {
            const auto* c = static_cast<const IceTUByte*>(color) + 4 * from;
            for (int k = 0; k < 4; ++k) px[k] = static_cast<float>(c[k]) / 255.0f;
            break;
          }
          case ICET_IMAGE_COLOR_RGBA_FLOAT: std::memcpy(px, static_cast<const float*>(color) + 4 * from, 16); break;
          case ICET_IMAGE_COLOR_RGB_FLOAT:
            std::memcpy(px, static_cast<const float*>(color) + 3 * from, 12);
            px[3] = 1.0f;
            break;
          default: px[3] = 1.0f;  // depth alone: an opaque fragment
        }
        px[4] = z;
      }
  }

  // The display rank's image of a tile from the compositor's frame.
  IceTImage output(const Frame& frame, const Viewport& tile, bool only_tile) {
    Image& out = c_.result;
    if (plan_.layout != Layout::rgbaz32) {
      void* pixels = const_cast<std::byte*>(frame.pixels.data());
      if (only_tile) {
        out.borrow(tile.width, tile.height, plan_.color, pixels, ICET_IMAGE_DEPTH_NONE, nullptr);
      } else {
        out.resize(tile.width, tile.height, plan_.color, ICET_IMAGE_DEPTH_NONE);
        std::memcpy(out.color(), pixels, frame.pixels.size());
      }
      return out.handle();
    }
    const IceTEnum depth = plan_.one_buffer && plan_.color != ICET_IMAGE_COLOR_NONE ? ICET_IMAGE_DEPTH_NONE : plan_.depth;
    out.resize(tile.width, tile.height, plan_.color, depth);
    unpack(frame, sortlast::api::Region{0, 0, tile.width, tile.height}, out);
    return out.handle();
  }

  // Writes the rgbaz32 pixels of `region` of the frame into `out` as the IceT formats: a blank pixel
  // (depth +inf) gets the background colour and depth 1.
  void unpack(const Frame& frame, const sortlast::api::Region& region, Image& out) const {
    const auto* in = reinterpret_cast<const float*>(frame.pixels.data());
    const auto w = static_cast<std::size_t>(frame.width);
    for (std::int64_t y = region.y0; y < region.y1; ++y)
      for (std::int64_t x = region.x0; x < region.x1; ++x) {
        const std::size_t i = static_cast<std::size_t>(y) * w + static_cast<std::size_t>(x);
        if (region.stride > 1 && ((region.rows ? y : static_cast<std::int64_t>(i)) - region.phase) % region.stride != 0)
          continue;
        const float* px = in + 5 * i;
        const bool blank = !(px[4] < INFINITY);
        switch (out.color_format()) {
          case ICET_IMAGE_COLOR_RGBA_UBYTE: {
            auto* c = static_cast<IceTUByte*>(out.color()) + 4 * i;
            if (blank) {
              std::memcpy(c, &plan_.blank_word, 4);
            } else {
              for (int k = 0; k < 4; ++k) c[k] = static_cast<IceTUByte>(std::lround(std::clamp(px[k], 0.0f, 1.0f) * 255.0f));
            }
            break;
          }
          case ICET_IMAGE_COLOR_RGBA_FLOAT:
            std::memcpy(static_cast<float*>(out.color()) + 4 * i, blank ? plan_.blank_color.data() : px, 16);
            break;
          case ICET_IMAGE_COLOR_RGB_FLOAT:
            std::memcpy(static_cast<float*>(out.color()) + 3 * i, blank ? plan_.blank_color.data() : px, 12);
            break;
          default: break;
        }
        if (out.depth_format() == ICET_IMAGE_DEPTH_FLOAT) out.depth()[i] = blank ? 1.0f : px[4];
      }
  }

  // With ICET_COLLECT_IMAGES off, each rank keeps its part of the tile as a run of pixels
  // (ICET_VALID_PIXELS_OFFSET, _NUM). sortlast's pieces are rectangles (or interleaved rows or
  // pixels), so they are exchanged once more into bands of whole rows, rank r holding rows
  // [r H / P, (r + 1) H / P).
  IceTImage keep_piece(const Frame& frame, const Viewport& tile, int t) {
    const double start = wall_time();
    const std::size_t pixel = plan_.layout == Layout::rgbaz32 ? 20 : color_bytes(plan_.color);
    const int ranks = current_size();
    const Band mine = band_of(plan_.rank, ranks, tile.height);
    exchange_into_band(frame, tile, mine, ranks, pixel);
    add_time(s_, ICET_COLLECT_TIME, wall_time() - start);
    return band_image(tile, mine, pixel, t);
  }

  // Every rank's region of the tile, from this rank's `mine`, gathered over the client's
  // communicator; entry r is rank r's. Collective.
  std::vector<sortlast::api::Region> all_regions(const sortlast::api::Region& mine, int ranks) const {
    const std::int64_t mine_flat[7] = {mine.x0, mine.y0, mine.x1, mine.y1, mine.phase, mine.stride, mine.rows ? 1 : 0};
    std::vector<std::int64_t> flat(static_cast<std::size_t>(ranks) * 7);
    MPI_Allgather(mine_flat, 7, MPI_INT64_T, flat.data(), 7, MPI_INT64_T, ctx_->mpi);
    std::vector<sortlast::api::Region> regions;
    regions.reserve(static_cast<std::size_t>(ranks));
    for (int r = 0; r < ranks; ++r) {
      const std::int64_t* f = &flat[static_cast<std::size_t>(r) * 7];
      regions.push_back(sortlast::api::Region{f[0], f[1], f[2], f[3], f[4], f[5], f[6] != 0});
    }
    return regions;
  }

  // Sends every one of `ranks` ranks this rank's pixels of `frame` in that rank's band, and writes
  // what arrives for this rank's band `mine` into c_.band, a tile-sized buffer of `pixel`-byte
  // pixels (the rest of it is left as it was). Collective over the client's communicator.
  void exchange_into_band(const Frame& frame, const Viewport& tile, Band mine, int ranks, std::size_t pixel) {
    const std::int64_t w = tile.width, h = tile.height;
    const std::vector<sortlast::api::Region> regions = all_regions(frame.region, ranks);
    Displacements send, recv;
    const std::vector<std::byte> sending = pack_by_band(frame, w, h, ranks, pixel, send);
    const std::size_t total = band_displacements(regions, w, mine, pixel, recv);
    std::vector<std::byte> received(total);
    MPI_Alltoallv(sending.data(), send.counts.data(), send.offsets.data(), MPI_BYTE, received.data(),
                  recv.counts.data(), recv.offsets.data(), MPI_BYTE, ctx_->mpi);
    c_.band.resize(static_cast<std::size_t>(w * h) * pixel);
    scatter_into_band(regions, w, mine, pixel, recv, received.data(), c_.band.data());
  }

  // This rank's image of tile t from its band `mine` of c_.band (`pixel`-byte pixels), in
  // c_.result, with ICET_VALID_PIXELS_* saying which pixels are valid; null when the band is empty.
  IceTImage band_image(const Viewport& tile, Band mine, std::size_t pixel, int t) {
    const std::int64_t w = tile.width, h = tile.height;
    const std::byte* band = c_.band.data();
    Image& out = c_.result;
    const std::int64_t offset = mine.y0 * w, count = (mine.y1 - mine.y0) * w;
    if (count == 0) {
      s_.set_integer(ICET_VALID_PIXELS_TILE, -1);
      s_.set_integer(ICET_VALID_PIXELS_OFFSET, 0);
      s_.set_integer(ICET_VALID_PIXELS_NUM, 0);
      return icetImageNull();
    }
    s_.set_integer(ICET_VALID_PIXELS_TILE, t);
    s_.set_integer(ICET_VALID_PIXELS_OFFSET, static_cast<IceTInt>(offset));
    s_.set_integer(ICET_VALID_PIXELS_NUM, static_cast<IceTInt>(count));
    if (plan_.layout == Layout::rgbaz32) {
      const IceTEnum depth = plan_.one_buffer && plan_.color != ICET_IMAGE_COLOR_NONE ? ICET_IMAGE_DEPTH_NONE : plan_.depth;
      out.resize(tile.width, tile.height, plan_.color, depth);
      const Frame banded{std::span<const std::byte>(band, static_cast<std::size_t>(w * h) * pixel), {}, w, h};
      unpack(banded, sortlast::api::Region{0, mine.y0, w, mine.y1}, out);
    } else {
      out.resize(tile.width, tile.height, plan_.color, ICET_IMAGE_DEPTH_NONE);
      std::memcpy(static_cast<std::byte*>(out.color()) + static_cast<std::size_t>(offset) * pixel,
                  band + static_cast<std::size_t>(offset) * pixel, static_cast<std::size_t>(count) * pixel);
    }
    return out.handle();
  }

  // A tile with neither colour nor depth: nothing to composite.
  IceTImage no_data(const Viewport& tile) {
    warning(ICET_INVALID_OPERATION, "icetDrawFrame", "compositing an image with no data");
    c_.result.resize(tile.width, tile.height, ICET_IMAGE_COLOR_NONE, ICET_IMAGE_DEPTH_NONE);
    return c_.result.handle();
  }

  // IceT's timers from sortlast's statistics of one tile.
  void record(const sortlast::api::Stats& st) {
    add_time(s_, ICET_COMPRESS_TIME, st.rank_t_encode);
    add_time(s_, ICET_BLEND_TIME, st.rank_t_composite);
    add_time(s_, ICET_COLLECT_TIME, st.rank_t_gather);
    s_.set_integer(ICET_BYTES_SENT, s_.integer(ICET_BYTES_SENT) + static_cast<IceTInt>(st.rank_bytes_sent));
  }

  IceTContext ctx_;
  State& s_;
  const Plan& plan_;
  const Containment& contained_;
  const Prerendered* pre_;
  Compositing& c_;
  bool floating_rendered_ = false;
};

IceTImage do_frame(const IceTDouble* projection, const IceTDouble* modelview, const IceTFloat* background,
                   const Prerendered* pre, const char* fn) {
  IceTContext ctx = current();
  State* sp = current_state(fn);
  if (sp == nullptr) return icetImageNull();
  State& s = *sp;
  if (s.boolean(ICET_IS_DRAWING_FRAME)) {
    error(ICET_INVALID_OPERATION, fn, "recursive frame draw (called from a draw callback)");
    return icetImageNull();
  }
  reset_timing(s);
  const double start = wall_time();
  use_matrices(s, projection, modelview, fn);
  use_background(s, background);
  s.set_integer(ICET_FRAME_COUNT, s.integer(ICET_FRAME_COUNT) + 1);
  const Containment contained = project_bounds(s);
  const int shown = s.integer(ICET_TILE_DISPLAYED);
  if (shown >= 0) {
    const Viewport v = tile_viewport(s, shown);
    s.set_integer(ICET_VALID_PIXELS_TILE, shown);
    s.set_integer(ICET_VALID_PIXELS_OFFSET, 0);
    s.set_integer(ICET_VALID_PIXELS_NUM, v.width * v.height);
  } else {
    s.set_integer(ICET_VALID_PIXELS_TILE, -1);
    s.set_integer(ICET_VALID_PIXELS_OFFSET, 0);
    s.set_integer(ICET_VALID_PIXELS_NUM, 0);
  }

  std::string problem;
  IceTEnum type = ICET_NO_ERROR;
  const Plan plan = plan_frame(ctx, s, pre != nullptr, problem, type);
  if (pre != nullptr && problem.empty()) {
    if (plan.color != ICET_IMAGE_COLOR_NONE && pre->color == nullptr) problem = "the colour buffer is null";
    else if (plan.depth != ICET_IMAGE_DEPTH_NONE && pre->depth == nullptr) problem = "the depth buffer is null";
    type = ICET_INVALID_VALUE;
  }
  if (!agree(ctx, problem, type, plan_hash(plan), fn)) return icetImageNull();

  IceTImage image = icetImageNull();
  s.set_boolean(ICET_IS_DRAWING_FRAME, true);
  try {
    image = FrameRun(ctx, plan, contained, pre).run();
  } catch (const std::exception& e) {
    // sortlast's compositor throws the same error on every rank.
    error(ICET_INVALID_VALUE, fn, e.what());
    image = icetImageNull();
  }
  s.set_boolean(ICET_IS_DRAWING_FRAME, false);

  const double total = wall_time() - start;
  s.set_double(ICET_TOTAL_DRAW_TIME, total);
  s.set_double(ICET_COMPOSITE_TIME, total - s.real(ICET_RENDER_TIME) - s.real(ICET_BUFFER_READ_TIME));
  s.set_double(ICET_BUFFER_WRITE_TIME, 0.0);
  return image;
}

}  // namespace
}  // namespace sortlast::icet

using namespace sortlast::icet;

extern "C" {

IceTImage icetDrawFrame(const IceTDouble* projection_matrix, const IceTDouble* modelview_matrix,
                        const IceTFloat* background_color) {
  if (State* s = current_state("icetDrawFrame")) s->set_boolean(ICET_PRE_RENDERED, false);
  return do_frame(projection_matrix, modelview_matrix, background_color, nullptr, "icetDrawFrame");
}

IceTImage icetCompositeImage(const IceTVoid* color_buffer, const IceTVoid* depth_buffer,
                             const IceTInt* valid_pixels_viewport, const IceTDouble* projection_matrix,
                             const IceTDouble* modelview_matrix, const IceTFloat* background_color) {
  State* s = current_state("icetCompositeImage");
  if (s == nullptr) return icetImageNull();
  s->set_boolean(ICET_PRE_RENDERED, true);
  if (valid_pixels_viewport != nullptr) s->set_integers(ICET_RENDERED_VIEWPORT, std::span<const IceTInt>(valid_pixels_viewport, 4));
  else s->set_integers(ICET_RENDERED_VIEWPORT, {});
  const Prerendered pre{color_buffer, depth_buffer};
  return do_frame(projection_matrix, modelview_matrix, background_color, &pre, "icetCompositeImage");
}

}  // extern "C"
