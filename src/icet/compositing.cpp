// IceT's modes and what they become in sortlast: icetStrategy, icetSingleImageStrategy and their
// names, icetCompositeMode, icetCompositeOrder, icetSetColorFormat, icetSetDepthFormat,
// icetDrawCallback; the layout and method of a frame; the compositors a context keeps.
#include "icet/compositing.hpp"

#include <algorithm>
#include <cstdlib>
#include <vector>

#include "icet/context.hpp"

namespace sortlast::icet {

Layout layout_of(IceTEnum mode, IceTEnum color, IceTEnum depth, std::string& problem) {
  if (mode == ICET_COMPOSITE_MODE_BLEND) {
    if (depth != ICET_IMAGE_DEPTH_NONE) problem = "cannot use blend compositing with a depth buffer";
    else if (color == ICET_IMAGE_COLOR_RGB_FLOAT) problem = "cannot use blend compositing without an alpha channel";
    else if (color == ICET_IMAGE_COLOR_RGBA_FLOAT) return Layout::rgba32;
    else if (color == ICET_IMAGE_COLOR_NONE) return Layout::empty;
    return Layout::rgba8;
  }
  if (depth == ICET_IMAGE_DEPTH_NONE) {
    if (color == ICET_IMAGE_COLOR_NONE) return Layout::empty;
    problem = "cannot use z-buffer compositing with no z-buffer";
  }
  return Layout::rgbaz32;
}

sortlast::api::PixelFormat pixel_format(Layout layout) {
  switch (layout) {
    case Layout::rgba8: return sortlast::api::PixelFormat::rgba8;
    case Layout::rgba32: return sortlast::api::PixelFormat::rgba32;
    default: return sortlast::api::PixelFormat::rgbaz32;
  }
}

MethodChoice method_for(IceTEnum single_image) {
  MethodChoice c;
  if (const char* env = std::getenv("SORTLAST_ICET_METHOD"); env != nullptr && *env != '\0') {
    c.method = env;
    return c;
  }
  // IceT's strategies composite the images of a round pairwise, in a binary tree over the
  // composite order, and sortlast's binary swap associates "over" the same way: with 8-bit
  // pixels rounded down as IceT rounds them, its images are IceT's to the bit (radix-k would
  // combine a round's images in order, which rounds differently in the last bit). So every
  // strategy maps onto bsbrc, with the folded remainder where IceT folds (icetStrategy only
  // decides how the tiles share the ranks, and every tile is composited in turn here).
  c.method = "bsbrc";
  if (single_image == ICET_SINGLE_IMAGE_STRATEGY_BSWAP_FOLDING) c.remainder = "fold";
  return c;
}

sortlast::api::Compositor& Compositing::compositor(MPI_Comm comm, const Key& key) {
  const auto found = std::find_if(entries_.begin(), entries_.end(), [&](const Entry& e) { return e.key == key; });
  if (found != entries_.end()) {
    std::rotate(found, found + 1, entries_.end());
    return *entries_.back().compositor;
  }
  sortlast::api::Options options;
  options.method = key.method;
  options.remainder = key.remainder;
  options.background = key.background;
  // IceT rounds each 8-bit product down; so does sortlast here, so that the images are IceT's.
  if (key.layout == Layout::rgba8) options.rounding = "down";
  auto made = std::make_unique<sortlast::api::Compositor>(comm, key.width, key.height, pixel_format(key.layout), options);
  // A few kept (tiles of two sizes, a background that comes and goes); the oldest goes first.
  constexpr std::size_t kKept = 4;
  if (entries_.size() == kKept) entries_.erase(entries_.begin());
  entries_.push_back({key, std::move(made)});
  return *entries_.back().compositor;
}

namespace {

bool valid_strategy(IceTEnum s) {
  return s == ICET_STRATEGY_DIRECT || s == ICET_STRATEGY_SEQUENTIAL || s == ICET_STRATEGY_SPLIT ||
         s == ICET_STRATEGY_REDUCE || s == ICET_STRATEGY_VTREE;
}

bool valid_single_image(IceTEnum s) {
  return s == ICET_SINGLE_IMAGE_STRATEGY_AUTOMATIC || s == ICET_SINGLE_IMAGE_STRATEGY_BSWAP ||
         s == ICET_SINGLE_IMAGE_STRATEGY_TREE || s == ICET_SINGLE_IMAGE_STRATEGY_RADIXK ||
         s == ICET_SINGLE_IMAGE_STRATEGY_RADIXKR || s == ICET_SINGLE_IMAGE_STRATEGY_BSWAP_FOLDING;
}

// Refuses a change of format inside a draw callback, as IceT does.
bool drawing(State& s, const char* function) {
  if (!s.boolean(ICET_IS_DRAWING_FRAME)) return false;
  error(ICET_INVALID_OPERATION, function, "cannot change the image format while drawing a frame");
  return true;
}

}  // namespace
}  // namespace sortlast::icet

using namespace sortlast::icet;

extern "C" {

void icetStrategy(IceTEnum strategy) {
  State* s = current_state("icetStrategy");
  if (s == nullptr) return;
  if (!valid_strategy(strategy)) {
    error(ICET_INVALID_ENUM, "icetStrategy", "invalid strategy " + hex(strategy));
    return;
  }
  s->set_integer(ICET_STRATEGY, static_cast<IceTInt>(strategy));
  // sortlast orders the composite with every method.
  s->set_boolean(ICET_STRATEGY_SUPPORTS_ORDERING, true);
}

const char* icetGetStrategyName(void) {
  State* s = current_state("icetGetStrategyName");
  if (s == nullptr) return nullptr;
  switch (static_cast<IceTEnum>(s->integer(ICET_STRATEGY))) {
    case ICET_STRATEGY_DIRECT: return "Direct";
    case ICET_STRATEGY_SEQUENTIAL: return "Sequential";
    case ICET_STRATEGY_SPLIT: return "Split";
    case ICET_STRATEGY_REDUCE: return "Reduce";
    case ICET_STRATEGY_VTREE: return "Virtual Tree";
    case kStrategyUndefined:
      error(ICET_INVALID_ENUM, "icetGetStrategyName", "no strategy set; call icetStrategy");
      return nullptr;
    default: return "<Invalid>";
  }
}

void icetSingleImageStrategy(IceTEnum strategy) {
  State* s = current_state("icetSingleImageStrategy");
  if (s == nullptr) return;
  if (!valid_single_image(strategy)) {
    error(ICET_INVALID_ENUM, "icetSingleImageStrategy", "invalid single image strategy " + hex(strategy));
    return;
  }
  s->set_integer(ICET_SINGLE_IMAGE_STRATEGY, static_cast<IceTInt>(strategy));
}

const char* icetGetSingleImageStrategyName(void) {
  State* s = current_state("icetGetSingleImageStrategyName");
  if (s == nullptr) return nullptr;
  switch (static_cast<IceTEnum>(s->integer(ICET_SINGLE_IMAGE_STRATEGY))) {
    case ICET_SINGLE_IMAGE_STRATEGY_AUTOMATIC: return "Automatic";
    case ICET_SINGLE_IMAGE_STRATEGY_BSWAP: return "Binary Swap";
    case ICET_SINGLE_IMAGE_STRATEGY_TREE: return "Binary Tree";
    case ICET_SINGLE_IMAGE_STRATEGY_RADIXK: return "Radix-k";
    case ICET_SINGLE_IMAGE_STRATEGY_RADIXKR: return "Radix-kr";
    case ICET_SINGLE_IMAGE_STRATEGY_BSWAP_FOLDING: return "Folded Binary Swap";
    default: return "<Invalid>";
  }
}

void icetCompositeMode(IceTEnum mode) {
  State* s = current_state("icetCompositeMode");
  if (s == nullptr) return;
  if (mode != ICET_COMPOSITE_MODE_Z_BUFFER && mode != ICET_COMPOSITE_MODE_BLEND) {
    error(ICET_INVALID_ENUM, "icetCompositeMode", "invalid composite mode " + hex(mode));
    return;
  }
  s->set_integer(ICET_COMPOSITE_MODE, static_cast<IceTInt>(mode));
}

void icetCompositeOrder(const IceTInt* process_ranks) {
  State* s = current_state("icetCompositeOrder");
  if (s == nullptr) return;
  const int n = s->integer(ICET_NUM_PROCESSES);
  if (process_ranks == nullptr) {
    error(ICET_INVALID_VALUE, "icetCompositeOrder", "the order is a null pointer");
    return;
  }
  std::vector<IceTInt> orders(static_cast<std::size_t>(n), -1);
  for (int i = 0; i < n; ++i) {
    const IceTInt r = process_ranks[i];
    if (r < 0 || r >= n || orders[static_cast<std::size_t>(r)] != -1) {
      error(ICET_INVALID_VALUE, "icetCompositeOrder",
            "invalid composite order: entry " + std::to_string(i) + " is " + std::to_string(r) +
                ", and the order must list each of the " + std::to_string(n) + " ranks once");
      return;
    }
    orders[static_cast<std::size_t>(r)] = i;
  }
  s->set_integers(ICET_PROCESS_ORDERS, orders);
  s->set_integers(ICET_COMPOSITE_ORDER, std::span<const IceTInt>(process_ranks, static_cast<std::size_t>(n)));
}

void icetSetColorFormat(IceTEnum color_format) {
  State* s = current_state("icetSetColorFormat");
  if (s == nullptr || drawing(*s, "icetSetColorFormat")) return;
  if (color_format != ICET_IMAGE_COLOR_RGBA_UBYTE && color_format != ICET_IMAGE_COLOR_RGBA_FLOAT &&
      color_format != ICET_IMAGE_COLOR_RGB_FLOAT && color_format != ICET_IMAGE_COLOR_NONE) {
    error(ICET_INVALID_ENUM, "icetSetColorFormat", "invalid colour format " + hex(color_format));
    return;
  }
  s->set_integer(ICET_COLOR_FORMAT, static_cast<IceTInt>(color_format));
}

void icetSetDepthFormat(IceTEnum depth_format) {
  State* s = current_state("icetSetDepthFormat");
  if (s == nullptr || drawing(*s, "icetSetDepthFormat")) return;
  if (depth_format != ICET_IMAGE_DEPTH_FLOAT && depth_format != ICET_IMAGE_DEPTH_NONE) {
    error(ICET_INVALID_ENUM, "icetSetDepthFormat", "invalid depth format " + hex(depth_format));
    return;
  }
  s->set_integer(ICET_DEPTH_FORMAT, static_cast<IceTInt>(depth_format));
}

void icetDrawCallback(IceTDrawCallbackType callback) {
  if (State* s = current_state("icetDrawCallback")) s->set_pointer(ICET_DRAW_FUNCTION, reinterpret_cast<const void*>(callback));
}

}  // extern "C"
