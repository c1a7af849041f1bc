// The display as IceT describes it: tiles of a global viewport, each shown by one rank; the
// geometry's bounds and how they project onto the tiles; the projection each tile is rendered
// with. Viewports are IceT's (x, y, width, height) in pixels with y from the bottom; matrices are
// OpenGL's, 16 doubles column by column. The arithmetic is IceT's, operation for operation, so that
// a client's draw callback gets the very matrices IceT would give it.
#pragma once

#include <IceT.h>

#include <array>
#include <vector>

#include "icet/state.hpp"

namespace sortlast::icet {

struct Viewport {
  IceTInt x = 0, y = 0, width = 0, height = 0;
  bool empty() const { return width <= 0 || height <= 0; }
};

// The part both viewports cover (IceT's far-away empty viewport when none).
Viewport intersect(const Viewport& a, const Viewport& b);

using Matrix = std::array<IceTDouble, 16>;
Matrix multiply(const Matrix& a, const Matrix& b);  // a * b
Matrix identity();
// The matrix the state holds in `pname` (ICET_PROJECTION_MATRIX, ICET_MODELVIEW_MATRIX), or the
// identity when it holds none.
Matrix matrix_of(const State& s, IceTEnum pname);

// No tiles, a 0 x 0 global viewport and physical render size (icetResetTiles).
void reset_tiles(State& s);

// Tile `tile`'s viewport in the global viewport.
Viewport tile_viewport(const State& s, int tile);
Viewport global_viewport(const State& s);

// The matrix that maps the global viewport's normalized coordinates onto those of the viewport
// (x, y, width, height) of it (icetGetViewportProject).
Matrix viewport_projection(const Viewport& global, IceTInt x, IceTInt y, IceTInt width, IceTInt height);

// The projection to render tile `tile` with into the lower left of the physical render buffer
// (icetProjectTile): the tile's viewport projection, corrected when the buffer is larger than the
// tile, times the frame's ICET_PROJECTION_MATRIX.
Matrix tile_projection(const State& s, int tile);

// What this rank's geometry covers in this frame: its projected bounds (the contained viewport,
// clipped to the global viewport, and the depth range), and the tiles it touches, narrowed to this
// rank's share when its data replication group renders the same geometry. Stored in the state as
// IceT stores it (ICET_CONTAINED_VIEWPORT, ICET_CONTAINED_TILES_MASK, ...).
struct Containment {
  Viewport contained;
  IceTDouble znear = -1, zfar = 1;
  std::vector<IceTBoolean> tiles;  // one per tile
};
Containment project_bounds(State& s);

}  // namespace sortlast::icet
