// What IceT's modes become in sortlast: the pixel format a frame composites in, the method an
// IceT strategy maps onto (or SORTLAST_ICET_METHOD names), and the compositors a context keeps
// from frame to frame (made collectively when what they composite changes).
#pragma once

#include <IceT.h>
#include <mpi.h>

#include <memory>
#include <string>
#include <vector>

#include "icet/image.hpp"
#include "sortlast/sortlast.hpp"

namespace sortlast::icet {

// ICET_STRATEGY_UNDEFINED: no strategy set yet (not in the public header).
constexpr IceTEnum kStrategyUndefined = static_cast<IceTEnum>(-1);

// How a frame's pixels travel through sortlast.
enum class Layout {
  rgba8,    // blend, RGBA ubyte colour: the IceT buffer as it is
  rgba32,   // blend, RGBA float colour: the IceT buffer as it is
  rgbaz32,  // z-buffer: colour (any, as floats, or none) and depth interleaved
  empty,    // z-buffer or blend with neither colour nor depth: nothing to composite
};

// The layout of a frame in `mode` with these formats, or the problem (IceT's own refusals: blend
// with a depth buffer or without alpha, z-buffer without depth) in `problem`.
Layout layout_of(IceTEnum mode, IceTEnum color_format, IceTEnum depth_format, std::string& problem);
sortlast::api::PixelFormat pixel_format(Layout layout);

// The sortlast method (and remainder) for IceT's single-image strategy, or the one
// $SORTLAST_ICET_METHOD names. docs/icet.md tabulates the mapping.
struct MethodChoice {
  std::string method;
  std::string remainder = "telescope";
};
MethodChoice method_for(IceTEnum single_image_strategy);

// A context's compositors and buffers, kept across frames.
class Compositing {
 public:
  struct Key {
    int width = 0, height = 0;
    Layout layout = Layout::rgba8;
    std::string method, remainder;
    std::vector<double> background;
    bool operator==(const Key&) const = default;
  };

  // The compositor for `key` on `comm`: the one of an earlier frame, or a new one (a collective
  // call: every rank asks for the same key in the same order). Throws api::Error on every rank.
  sortlast::api::Compositor& compositor(MPI_Comm comm, const Key& key);

  Image render_buffer;    // what the draw callback renders into (the physical render size)
  Image tile_input;       // a tile's pixels when they are not the render buffer's, in layout
  Image result;           // what icetDrawFrame returns
  std::vector<float> depth_scratch;  // a tile's rgbaz32 pixels
  std::vector<std::byte> band;       // this rank's band of a tile kept distributed

 private:
  struct Entry {
    Key key;
    std::unique_ptr<sortlast::api::Compositor> compositor;
  };
  std::vector<Entry> entries_;  // most recently used last
};

}  // namespace sortlast::icet
