// Tiles, bounds and projections: icetResetTiles, icetAddTile, icetPhysicalRenderSize,
// icetBoundingBox*, icetBoundingVertices, icetDataReplicationGroup(Color), and the projection of
// the bounds onto the tiles that opens every frame.
#include "icet/tiles.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

#include "icet/context.hpp"

namespace sortlast::icet {

Viewport intersect(const Viewport& a, const Viewport& b) {
  const IceTInt x0 = std::max(a.x, b.x), y0 = std::max(a.y, b.y);
  const IceTInt x1 = std::min(a.x + a.width, b.x + b.width), y1 = std::min(a.y + a.height, b.y + b.height);
  if (x1 - x0 > 0 && y1 - y0 > 0) return {x0, y0, x1 - x0, y1 - y0};
  return {-1000000, -1000000, 0, 0};
}

// Entry (row, column) of a column-major matrix.
static IceTDouble& at(Matrix& m, int row, int column) { return m[static_cast<std::size_t>(column * 4 + row)]; }
static IceTDouble at(const Matrix& m, int row, int column) { return m[static_cast<std::size_t>(column * 4 + row)]; }

Matrix multiply(const Matrix& a, const Matrix& b) {
  Matrix c{};
  for (int row = 0; row < 4; ++row)
    for (int column = 0; column < 4; ++column) {
      at(c, row, column) = 0.0;
      for (int k = 0; k < 4; ++k) at(c, row, column) += at(a, row, k) * at(b, k, column);
    }
  return c;
}

Matrix identity() { return {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1}; }

void reset_tiles(State& s) {
  s.set_integer(ICET_NUM_TILES, 0);
  s.set_integers(ICET_TILE_VIEWPORTS, {});
  s.set_integer(ICET_TILE_DISPLAYED, -1);
  s.set_integers(ICET_DISPLAY_NODES, {});
  const IceTInt none[4] = {0, 0, 0, 0};
  s.set_integers(ICET_GLOBAL_VIEWPORT, none);
  s.set_integer(ICET_TILE_MAX_WIDTH, 0);
  s.set_integer(ICET_TILE_MAX_HEIGHT, 0);
  s.set_integer(ICET_PHYSICAL_RENDER_WIDTH, 0);
  s.set_integer(ICET_PHYSICAL_RENDER_HEIGHT, 0);
}

Viewport tile_viewport(const State& s, int tile) {
  const auto v = s.integers(ICET_TILE_VIEWPORTS);
  const auto i = static_cast<std::size_t>(tile) * 4;
  if (tile < 0 || i + 4 > v.size()) return {};
  return {v[i], v[i + 1], v[i + 2], v[i + 3]};
}

Viewport global_viewport(const State& s) {
  const auto v = s.integers(ICET_GLOBAL_VIEWPORT);
  if (v.size() < 4) return {};
  return {v[0], v[1], v[2], v[3]};
}

Matrix viewport_projection(const Viewport& g, IceTInt x, IceTInt y, IceTInt width, IceTInt height) {
  Matrix m{};
  m[0] = static_cast<IceTDouble>(g.width) / width;
  m[5] = static_cast<IceTDouble>(g.height) / height;
  m[10] = 1.0;
  m[12] = static_cast<IceTDouble>(g.width + 2 * g.x - 2 * x - width) / width;
  m[13] = static_cast<IceTDouble>(g.height + 2 * g.y - 2 * y - height) / height;
  m[15] = 1.0;
  return m;
}

// The orthographic projection of the box (IceT's icetMatrixOrtho, as glOrtho).
static Matrix ortho(IceTDouble left, IceTDouble right, IceTDouble bottom, IceTDouble top, IceTDouble znear,
                    IceTDouble zfar) {
  Matrix m{};
  m[0] = 2.0 / (right - left);
  m[5] = 2.0 / (top - bottom);
  m[10] = -2.0 / (zfar - znear);
  m[12] = -(right + left) / (right - left);
  m[13] = -(top + bottom) / (top - bottom);
  m[14] = -(zfar + znear) / (zfar - znear);
  m[15] = 1.0;
  return m;
}

Matrix matrix_of(const State& s, IceTEnum pname) {
  Matrix m = identity();
  const auto d = s.doubles(pname);
  if (d.size() >= 16) std::copy(d.begin(), d.begin() + 16, m.begin());
  return m;
}

Matrix tile_projection(const State& s, int tile) {
  const Viewport t = tile_viewport(s, tile);
  Matrix tile_proj = viewport_projection(global_viewport(s), t.x, t.y, t.width, t.height);
  const IceTInt physical_width = s.integer(ICET_PHYSICAL_RENDER_WIDTH);
  const IceTInt physical_height = s.integer(ICET_PHYSICAL_RENDER_HEIGHT);
  if (physical_width != t.width || physical_height != t.height) {
    // The buffer is larger than the tile: the tile goes to its lower left corner.
    const Matrix shift = ortho(-1.0, 2.0 * physical_width / t.width - 1.0, -1.0,
                               2.0 * physical_height / t.height - 1.0, 1.0, -1.0);
    tile_proj = multiply(shift, tile_proj);
  }
  return multiply(tile_proj, matrix_of(s, ICET_PROJECTION_MATRIX));
}

namespace {

// The viewport (in the global viewport) and depth range that the bounding vertices cover.
void contained_by_bounds(const State& s, Viewport& contained, IceTDouble& znear, IceTDouble& zfar) {
  const Viewport g = global_viewport(s);
  // Normalized x and y to viewport pixels; z doubled so that the w division leaves it normalized.
  Matrix to_pixels{};
  to_pixels[0] = g.width;
  to_pixels[5] = g.height;
  to_pixels[10] = 2.0;
  to_pixels[12] = g.width + g.x * 2.0;
  to_pixels[13] = g.height + g.y * 2.0;
  to_pixels[15] = 2.0;
  const Matrix total =
      multiply(to_pixels, multiply(matrix_of(s, ICET_PROJECTION_MATRIX), matrix_of(s, ICET_MODELVIEW_MATRIX)));

  const auto bounds = s.doubles(ICET_GEOMETRY_BOUNDS);
  const std::size_t n = std::min<std::size_t>(static_cast<std::size_t>(std::max(s.integer(ICET_NUM_BOUNDING_VERTS), 0)),
                                              bounds.size() / 3);
  std::vector<std::array<IceTDouble, 4>> v(n);
  for (std::size_t i = 0; i < n; ++i) {
    const IceTDouble p[4] = {bounds[3 * i], bounds[3 * i + 1], bounds[3 * i + 2], 1.0};
    for (int row = 0; row < 4; ++row) {
      v[i][static_cast<std::size_t>(row)] = 0.0;
      for (int k = 0; k < 4; ++k) v[i][static_cast<std::size_t>(row)] += at(total, row, k) * p[k];
    }
  }

  IceTDouble left = g.x + g.width, right = g.x, bottom = g.y + g.height, top = g.y;
  auto include = [&](IceTDouble x, IceTDouble y) {
    left = std::min(left, x);
    right = std::max(right, x);
    bottom = std::min(bottom, y);
    top = std::max(top, y);
  };
  for (const auto& p : v) {
    if (p[2] + p[3] >= 0.0) {  // in front of the near plane
      const IceTDouble inv = 1.0 / p[3];
      include(p[0] * inv, p[1] * inv);
      const IceTDouble z = p[2] * inv;
      znear = std::min(znear, z);
      zfar = std::max(zfar, z);
    } else {
      // Behind the near plane its projection misleads: use where each segment to a vertex in
      // front of the plane crosses it.
      for (const auto& q : v) {
        if (q[2] + q[3] < 0.0) continue;
        const IceTDouble t = (q[2] + q[3]) / (q[2] - p[2] + q[3] - p[3]);
        const IceTDouble inv = 1.0 / ((p[3] - q[3]) * t + q[3]);
        include(((p[0] - q[0]) * t + q[0]) * inv, ((p[1] - q[1]) * t + q[1]) * inv);
      }
    }
  }
  left = std::max(std::floor(left), static_cast<IceTDouble>(g.x));
  right = std::min(std::ceil(right), static_cast<IceTDouble>(g.x + g.width));
  bottom = std::max(std::floor(bottom), static_cast<IceTDouble>(g.y));
  top = std::min(std::ceil(top), static_cast<IceTDouble>(g.y + g.height));
  znear = std::max(znear, -1.0);
  zfar = std::min(zfar, 1.0);
  contained = {static_cast<IceTInt>(left), static_cast<IceTInt>(bottom), static_cast<IceTInt>(right - left),
               static_cast<IceTInt>(top - bottom)};
}

// The tiles `contained` overlaps, within the depth range.
std::vector<IceTBoolean> tiles_touched(const State& s, const Viewport& c, IceTDouble znear, IceTDouble zfar) {
  const int tiles = s.integer(ICET_NUM_TILES);
  std::vector<IceTBoolean> touched(static_cast<std::size_t>(std::max(tiles, 0)), ICET_FALSE);
  for (int i = 0; i < tiles; ++i) {
    const Viewport t = tile_viewport(s, i);
    touched[static_cast<std::size_t>(i)] = znear <= 1.0 && zfar >= -1.0 && c.x < t.x + t.width && c.x + c.width > t.x &&
                                           c.y < t.y + t.height && c.y + c.height > t.y;
  }
  return touched;
}

// A data replication group renders the same geometry: each member takes a share of the screen
// (a tile, or a strip of one, or a piece of the contained viewport), as IceT assigns them.
void share_with_replicas(const State& s, Containment& c) {
  const int group_size = s.integer(ICET_DATA_REPLICATION_GROUP_SIZE);
  if (group_size <= 1) return;
  const int rank = s.integer(ICET_RANK);
  std::vector<IceTInt> group(s.integers(ICET_DATA_REPLICATION_GROUP).begin(),
                             s.integers(ICET_DATA_REPLICATION_GROUP).end());
  group.resize(static_cast<std::size_t>(group_size), -1);
  const auto display = s.integers(ICET_DISPLAY_NODES);
  std::vector<int> contained;
  for (std::size_t t = 0; t < c.tiles.size(); ++t)
    if (c.tiles[t]) contained.push_back(static_cast<int>(t));

  int members = group_size;
  if (members >= static_cast<int>(contained.size())) {
    int rendering = -1, sharing = 0, share = -1;
    // A member that displays a contained tile renders that tile alone (the first such tile).
    for (std::size_t i = 0; i < contained.size(); ++i) {
      const int tile = contained[i];
      const auto where = std::find(group.begin(), group.begin() + members, display[static_cast<std::size_t>(tile)]);
      if (where == group.begin() + members) continue;
      if (*where == rank) {
        rendering = tile;
        sharing = 1;
        share = 0;
      }
      contained[i] = contained.back();
      contained.pop_back();
      --members;
      *where = group[static_cast<std::size_t>(members)];
      break;
    }
    // The other members go round the remaining tiles.
    if (!contained.empty()) {
      int per_tile = 0;
      for (int member = 0, i = 0; member < members; ++member, ++i) {
        if (i >= static_cast<int>(contained.size())) {
          i = 0;
          ++per_tile;
        }
        if (group[static_cast<std::size_t>(member)] == rank) {
          rendering = contained[static_cast<std::size_t>(i)];
          share = per_tile;
          sharing = per_tile + 1;
        } else if (rendering == contained[static_cast<std::size_t>(i)]) {
          ++sharing;
        }
      }
    }
    if (rendering >= 0) {
      const Viewport t = tile_viewport(s, rendering);
      const IceTInt length = t.width / sharing;
      c.contained = {t.x + share * length, t.y, share == sharing - 1 ? t.width - share * length : length, t.height};
    } else {
      c.contained = {-10000, -10000, 0, 0};
    }
    for (std::size_t t = 0; t < c.tiles.size(); ++t) c.tiles[t] = static_cast<int>(t) == rendering;
  } else {
    // More tiles than members: split the contained viewport among them.
    std::size_t offset = 0;
    for (int factor = 2; factor <= members;) {
      const int axis = c.contained.width < c.contained.height ? 1 : 0;
      while (members % factor != 0) ++factor;
      IceTInt& extent = axis ? c.contained.height : c.contained.width;
      IceTInt& start = axis ? c.contained.y : c.contained.x;
      const IceTInt length = extent / factor;
      const auto begin = group.begin() + static_cast<std::ptrdiff_t>(offset);
      const auto me = std::find(begin, begin + members, rank);
      const int position = static_cast<int>(me - begin);
      members /= factor;
      const int piece = position / members;
      offset += static_cast<std::size_t>(piece * members);
      extent = piece == factor - 1 ? extent - piece * length : length;
      start += piece * length;
    }
    c.tiles = tiles_touched(s, c.contained, 0.0, 0.0);
  }
}

}  // namespace

Containment project_bounds(State& s) {
  Containment c;
  if (s.integer(ICET_NUM_BOUNDING_VERTS) < 1) {
    c.contained = global_viewport(s);  // no bounds: the geometry may cover it all
  } else {
    c.znear = 1.0;
    c.zfar = -1.0;
    contained_by_bounds(s, c.contained, c.znear, c.zfar);
  }
  if (s.boolean(ICET_PRE_RENDERED)) {
    const auto rendered = s.integers(ICET_RENDERED_VIEWPORT);
    if (rendered.size() == 4) c.contained = intersect({rendered[0], rendered[1], rendered[2], rendered[3]}, c.contained);
  }
  c.tiles = tiles_touched(s, c.contained, c.znear, c.zfar);
  share_with_replicas(s, c);

  const IceTInt contained[4] = {c.contained.x, c.contained.y, c.contained.width, c.contained.height};
  s.set_integers(ICET_CONTAINED_VIEWPORT, contained);
  s.set_doubles(ICET_NEAR_DEPTH, std::span<const IceTDouble>(&c.znear, 1));
  s.set_doubles(ICET_FAR_DEPTH, std::span<const IceTDouble>(&c.zfar, 1));
  std::vector<IceTInt> list;
  for (std::size_t t = 0; t < c.tiles.size(); ++t)
    if (c.tiles[t]) list.push_back(static_cast<IceTInt>(t));
  s.set_integer(ICET_NUM_CONTAINED_TILES, static_cast<IceTInt>(list.size()));
  s.set_integers(ICET_CONTAINED_TILES_LIST, list);
  s.set(ICET_CONTAINED_TILES_MASK, ICET_BOOLEAN, static_cast<IceTSizeType>(c.tiles.size()), c.tiles.data());
  return c;
}

}  // namespace sortlast::icet

using namespace sortlast::icet;

extern "C" {

void icetResetTiles(void) {
  if (State* s = current_state("icetResetTiles")) reset_tiles(*s);
}

int icetAddTile(IceTInt x, IceTInt y, IceTSizeType width, IceTSizeType height, int display_rank) {
  State* s = current_state("icetAddTile");
  if (s == nullptr) return -1;
  if (width < 1 || height < 1) {
    error(ICET_INVALID_VALUE, "icetAddTile", "a tile of " + std::to_string(width) + "x" + std::to_string(height) +
                                                 " has no pixels");
    return -1;
  }
  const int tiles = s->integer(ICET_NUM_TILES);
  const int processes = s->integer(ICET_NUM_PROCESSES);
  if (display_rank < 0 || display_rank >= processes) {
    error(ICET_INVALID_VALUE, "icetAddTile",
          "display rank " + std::to_string(display_rank) + " of tile " + std::to_string(tiles) + " is not a rank of " +
              std::to_string(processes));
    return -1;
  }
  std::vector<IceTInt> display(s->integers(ICET_DISPLAY_NODES).begin(), s->integers(ICET_DISPLAY_NODES).end());
  display.resize(static_cast<std::size_t>(tiles));
  for (int i = 0; i < tiles; ++i)
    if (display[static_cast<std::size_t>(i)] == display_rank) {
      error(ICET_INVALID_VALUE, "icetAddTile",
            "rank " + std::to_string(display_rank) + " already displays tile " + std::to_string(i) + ", so it cannot display tile " +
                std::to_string(tiles));
      return -1;
    }
  display.push_back(display_rank);
  s->set_integers(ICET_DISPLAY_NODES, display);
  if (display_rank == s->integer(ICET_RANK)) s->set_integer(ICET_TILE_DISPLAYED, tiles);

  std::vector<IceTInt> viewports(s->integers(ICET_TILE_VIEWPORTS).begin(), s->integers(ICET_TILE_VIEWPORTS).end());
  viewports.resize(static_cast<std::size_t>(tiles) * 4);
  IceTInt x0 = x, y0 = y, x1 = x + width, y1 = y + height;
  for (int i = 0; i < tiles; ++i) {
    const IceTInt* v = &viewports[static_cast<std::size_t>(i) * 4];
    x0 = std::min(x0, v[0]);
    y0 = std::min(y0, v[1]);
    x1 = std::max(x1, v[0] + v[2]);
    y1 = std::max(y1, v[1] + v[3]);
  }
  viewports.insert(viewports.end(), {x, y, width, height});
  s->set_integer(ICET_NUM_TILES, tiles + 1);
  s->set_integers(ICET_TILE_VIEWPORTS, viewports);
  const IceTInt global[4] = {x0, y0, x1 - x0, y1 - y0};
  s->set_integers(ICET_GLOBAL_VIEWPORT, global);
  const IceTInt max_width = std::max(s->integer(ICET_TILE_MAX_WIDTH), width);
  const IceTInt max_height = std::max(s->integer(ICET_TILE_MAX_HEIGHT), height);
  s->set_integer(ICET_TILE_MAX_WIDTH, max_width);
  s->set_integer(ICET_TILE_MAX_HEIGHT, max_height);
  s->set_integer(ICET_PHYSICAL_RENDER_WIDTH, max_width);
  s->set_integer(ICET_PHYSICAL_RENDER_HEIGHT, max_height);
  return tiles;
}

void icetPhysicalRenderSize(IceTInt width, IceTInt height) {
  State* s = current_state("icetPhysicalRenderSize");
  if (s == nullptr) return;
  if (width < s->integer(ICET_TILE_MAX_WIDTH) || height < s->integer(ICET_TILE_MAX_HEIGHT))
    warning(ICET_INVALID_VALUE, "icetPhysicalRenderSize",
            "physical render size " + std::to_string(width) + "x" + std::to_string(height) +
                " is too small to render every tile");
  s->set_integer(ICET_PHYSICAL_RENDER_WIDTH, width);
  s->set_integer(ICET_PHYSICAL_RENDER_HEIGHT, height);
}

void icetBoundingBoxd(IceTDouble x_min, IceTDouble x_max, IceTDouble y_min, IceTDouble y_max, IceTDouble z_min,
                      IceTDouble z_max) {
  State* s = current_state("icetBoundingBoxd");
  if (s == nullptr) return;
  std::vector<IceTDouble> corners;
  for (IceTDouble x : {x_min, x_max})
    for (IceTDouble y : {y_min, y_max})
      for (IceTDouble z : {z_min, z_max}) corners.insert(corners.end(), {x, y, z});
  s->set_doubles(ICET_GEOMETRY_BOUNDS, corners);
  s->set_integer(ICET_NUM_BOUNDING_VERTS, 8);
}

void icetBoundingBoxf(IceTFloat x_min, IceTFloat x_max, IceTFloat y_min, IceTFloat y_max, IceTFloat z_min,
                      IceTFloat z_max) {
  icetBoundingBoxd(x_min, x_max, y_min, y_max, z_min, z_max);
}

void icetBoundingVertices(IceTInt size, IceTEnum type, IceTSizeType stride, IceTSizeType count,
                          const IceTVoid* pointer) {
  State* s = current_state("icetBoundingVertices");
  if (s == nullptr) return;
  if (count < 1) {
    s->set_doubles(ICET_GEOMETRY_BOUNDS, {});
    s->set_integer(ICET_NUM_BOUNDING_VERTS, 0);
    return;
  }
  if (type != ICET_SHORT && type != ICET_INT && type != ICET_FLOAT && type != ICET_DOUBLE) {
    error(ICET_INVALID_ENUM, "icetBoundingVertices", "bad vertex type " + hex(type));
    return;
  }
  if (pointer == nullptr || size < 1) {
    error(ICET_INVALID_VALUE, "icetBoundingVertices", "no vertices to read (null pointer or size < 1)");
    return;
  }
  const std::size_t width = type_width(type);
  if (stride < 1) stride = static_cast<IceTSizeType>(static_cast<std::size_t>(size) * width);
  // Coordinate j of vertex i; a fourth coordinate, when given, divides the first three.
  auto coordinate = [&](IceTSizeType i, int j) -> IceTDouble {
    const auto* base = static_cast<const std::byte*>(pointer) + static_cast<std::size_t>(i) * static_cast<std::size_t>(stride) +
                       static_cast<std::size_t>(j) * width;
    switch (type) {
      case ICET_SHORT: { IceTShort v; std::memcpy(&v, base, sizeof v); return v; }
      case ICET_INT: { IceTInt v; std::memcpy(&v, base, sizeof v); return v; }
      case ICET_FLOAT: { IceTFloat v; std::memcpy(&v, base, sizeof v); return v; }
      default: { IceTDouble v; std::memcpy(&v, base, sizeof v); return v; }
    }
  };
  std::vector<IceTDouble> vertices(static_cast<std::size_t>(count) * 3);
  for (IceTSizeType i = 0; i < count; ++i)
    for (int j = 0; j < 3; ++j) {
      IceTDouble v = j < size ? coordinate(i, j) : 0.0;
      if (size >= 4) v /= coordinate(i, 3);
      vertices[static_cast<std::size_t>(i) * 3 + static_cast<std::size_t>(j)] = v;
    }
  s->set_doubles(ICET_GEOMETRY_BOUNDS, vertices);
  s->set_integer(ICET_NUM_BOUNDING_VERTS, static_cast<IceTInt>(count));
}

void icetDataReplicationGroup(IceTInt size, const IceTInt* processes) {
  State* s = current_state("icetDataReplicationGroup");
  if (s == nullptr) return;
  const IceTInt rank = s->integer(ICET_RANK);
  if (size < 1 || processes == nullptr || std::find(processes, processes + size, rank) == processes + size) {
    error(ICET_INVALID_VALUE, "icetDataReplicationGroup", "this process is not part of its data replication group");
    return;
  }
  s->set_integers(ICET_DATA_REPLICATION_GROUP_SIZE, std::span<const IceTInt>(&size, 1));
  s->set_integers(ICET_DATA_REPLICATION_GROUP, std::span<const IceTInt>(processes, static_cast<std::size_t>(size)));
}

void icetDataReplicationGroupColor(IceTInt color) {
  IceTContext c = current();
  State* s = current_state("icetDataReplicationGroupColor");
  if (s == nullptr) return;
  const int processes = s->integer(ICET_NUM_PROCESSES);
  std::vector<IceTInt> colors(static_cast<std::size_t>(processes));
  c->communicator->Allgather(c->communicator, &color, 1, ICET_INT, colors.data());
  std::vector<IceTInt> group;
  for (int r = 0; r < processes; ++r)
    if (colors[static_cast<std::size_t>(r)] == color) group.push_back(r);
  icetDataReplicationGroup(static_cast<IceTInt>(group.size()), group.data());
}

}  // extern "C"
