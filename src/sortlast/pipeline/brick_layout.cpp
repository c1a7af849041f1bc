#include "sortlast/pipeline/brick_layout.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <queue>
#include <stdexcept>
#include <string>

namespace sortlast {
namespace {

constexpr int kGhostTag = 3201;

std::string box_string(const Box3& b) {
  return "[" + std::to_string(b.lo[0]) + ", " + std::to_string(b.hi[0]) + ") x [" + std::to_string(b.lo[1]) + ", " +
         std::to_string(b.hi[1]) + ") x [" + std::to_string(b.lo[2]) + ", " + std::to_string(b.hi[2]) + ")";
}

std::string rank_box(int rank, const Box3& b) { return "rank " + std::to_string(rank) + "'s box " + box_string(b); }

bool no_brick(const Box3& b) { return b.empty(); }

// Whether two boxes' extents overlap with positive length on every axis but `axis`.
bool faces_meet(const Box3& a, const Box3& b, int axis) {
  for (int k = 0; k < 3; ++k)
    if (k != axis && (std::min(a.hi[k], b.hi[k]) <= std::max(a.lo[k], b.lo[k]))) return false;
  return true;
}

}  // namespace

Box3 intersection(const Box3& a, const Box3& b) {
  Box3 c;
  for (int k = 0; k < 3; ++k) {
    c.lo[k] = std::max(a.lo[k], b.lo[k]);
    c.hi[k] = std::max(c.lo[k], std::min(a.hi[k], b.hi[k]));
  }
  return c;
}

std::int64_t box_voxels(const Box3& box) {
  if (box.empty()) return 0;
  return (box.hi[0] - box.lo[0]) * (box.hi[1] - box.lo[1]) * (box.hi[2] - box.lo[2]);
}

std::vector<Box3> box_minus(const Box3& box, const Box3& cut) {
  std::vector<Box3> parts;
  if (box.empty()) return parts;
  if (intersection(box, cut).empty()) return {box};
  Box3 rest = box;
  for (int a = 0; a < 3; ++a) {
    if (rest.lo[a] < cut.lo[a]) {
      Box3 slab = rest;
      slab.hi[a] = cut.lo[a];
      parts.push_back(slab);
      rest.lo[a] = cut.lo[a];
    }
    if (rest.hi[a] > cut.hi[a]) {
      Box3 slab = rest;
      slab.lo[a] = cut.hi[a];
      parts.push_back(slab);
      rest.hi[a] = cut.hi[a];
    }
  }
  return parts;
}

void copy_box(const std::byte* src, const Box3& from, std::byte* dst, const Box3& to, const Box3& box,
              std::size_t bytes) {
  if (box.empty()) return;
  const std::int64_t fx = from.hi[0] - from.lo[0], fxy = fx * (from.hi[1] - from.lo[1]);
  const std::int64_t tx = to.hi[0] - to.lo[0], txy = tx * (to.hi[1] - to.lo[1]);
  const auto row = static_cast<std::size_t>(box.hi[0] - box.lo[0]) * bytes;
  for (std::int64_t z = box.lo[2]; z < box.hi[2]; ++z)
    for (std::int64_t y = box.lo[1]; y < box.hi[1]; ++y) {
      const std::int64_t s = (z - from.lo[2]) * fxy + (y - from.lo[1]) * fx + (box.lo[0] - from.lo[0]);
      const std::int64_t d = (z - to.lo[2]) * txy + (y - to.lo[1]) * tx + (box.lo[0] - to.lo[0]);
      std::memcpy(dst + static_cast<std::size_t>(d) * bytes, src + static_cast<std::size_t>(s) * bytes, row);
    }
}

BrickLayout BrickLayout::agree(Communicator& comm, const CallerBrickSpec& mine) {
  std::vector<Bytes> all;
  comm.gather(std::as_bytes(std::span(&mine, 1)), all, 0);
  Bytes table;
  if (comm.rank() == 0)
    for (const Bytes& b : all) table.insert(table.end(), b.begin(), b.end());
  comm.broadcast(table, 0);
  if (table.size() != sizeof(CallerBrickSpec) * static_cast<std::size_t>(comm.size()))
    throw std::runtime_error("malformed brick layout message");
  std::vector<CallerBrickSpec> specs(static_cast<std::size_t>(comm.size()));
  std::memcpy(specs.data(), table.data(), table.size());
  return check(std::move(specs));
}

BrickLayout BrickLayout::check(std::vector<CallerBrickSpec> specs) {
  if (specs.empty()) throw std::invalid_argument("a brick layout needs one rank or more");
  const CallerBrickSpec& first = specs.front();
  validate_geometry(first.dims, first.spacing, "the global volume");
  const auto t = first.type;
  if (t != VoxelType::uint8 && t != VoxelType::int8 && t != VoxelType::uint16 && t != VoxelType::int16 &&
      t != VoxelType::float32)
    throw std::invalid_argument("voxel type " + std::string(voxel_type_name(t)) +
                                " is not one a brick may have (uint8, int8, uint16, int16, float32)");
  std::int64_t covered = 0;
  for (std::size_t r = 0; r < specs.size(); ++r) {
    const CallerBrickSpec& s = specs[r];
    const std::string who = "rank " + std::to_string(r);
    if (s.dims != first.dims)
      throw std::invalid_argument(who + " gives the global dimensions " + dims_string(s.dims) + ", rank 0 " +
                                  dims_string(first.dims));
    if (s.spacing != first.spacing) throw std::invalid_argument(who + " gives another spacing than rank 0");
    if (s.type != first.type)
      throw std::invalid_argument(who + " gives " + std::string(voxel_type_name(s.type)) + " voxels, rank 0 " +
                                  std::string(voxel_type_name(first.type)));
    if (s.ghost < 0 || s.ghost > 16)
      throw std::invalid_argument(who + " gives " + std::to_string(s.ghost) + " ghost layers (0..16 allowed)");
    for (int a = 0; a < 3; ++a)
      if (s.voxels.hi[a] < s.voxels.lo[a])
        throw std::invalid_argument(rank_box(static_cast<int>(r), s.voxels) + " ends before it begins");
    if (no_brick(s.voxels)) continue;
    for (int a = 0; a < 3; ++a)
      if (s.voxels.lo[a] < 0 || s.voxels.hi[a] > s.dims[a])
        throw std::invalid_argument(rank_box(static_cast<int>(r), s.voxels) + " is outside the volume of " +
                                    dims_string(s.dims) + " voxels");
    for (std::size_t q = 0; q < r; ++q)
      if (!no_brick(specs[q].voxels) && !intersection(s.voxels, specs[q].voxels).empty())
        throw std::invalid_argument(rank_box(static_cast<int>(q), specs[q].voxels) + " and " +
                                    rank_box(static_cast<int>(r), s.voxels) + " overlap");
    covered += box_voxels(s.voxels);
  }
  const std::int64_t all = first.dims[0] * first.dims[1] * first.dims[2];
  if (covered != all)
    throw std::invalid_argument("the ranks' boxes cover " + std::to_string(covered) + " of the " +
                                std::to_string(all) + " voxels of the " + dims_string(first.dims) +
                                " volume: they leave a hole");
  BrickLayout layout;
  layout.specs_ = std::move(specs);
  // Every orthographic view: its order depends only on the signs of the direction's components,
  // and a zero component drops constraints, so the eight sign patterns stand for all.
  for (int octant = 0; octant < 8; ++octant)
    (void)layout.order_by([&](int a, std::int64_t) { return (octant >> a & 1) ? 1 : -1; });
  return layout;
}

Box3 BrickLayout::samples(int rank) const {
  Box3 s = voxels(rank);
  if (no_brick(s)) return Box3{};
  for (int a = 0; a < 3; ++a) s.hi[a] = std::min(s.hi[a], dims()[a] - 1);
  return s.empty() ? Box3{} : s;
}

Box3 BrickLayout::stored(int rank) const {
  const Box3 s = samples(rank);
  return s.empty() ? Box3{} : stored_voxels(s, dims(), kGhostVoxels);
}

Box3 BrickLayout::given(int rank) const {
  const Box3& v = voxels(rank);
  if (no_brick(v)) return Box3{};
  Box3 g;
  for (int a = 0; a < 3; ++a) {
    g.lo[a] = std::max<std::int64_t>(0, v.lo[a] - spec(rank).ghost);
    g.hi[a] = std::min(dims()[a], v.hi[a] + spec(rank).ghost);
  }
  return g;
}

template <class Side>
std::vector<int> BrickLayout::order_by(Side before) const {
  // Kahn's algorithm over "comes before" between bricks that share a face, lowest rank first.
  const int n = size();
  std::vector<Box3> boxes(static_cast<std::size_t>(n));
  for (int r = 0; r < n; ++r) boxes[static_cast<std::size_t>(r)] = samples(r);
  std::vector<std::vector<int>> after(static_cast<std::size_t>(n));
  std::vector<int> waiting(static_cast<std::size_t>(n), 0);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const Box3 &a = boxes[static_cast<std::size_t>(i)], &b = boxes[static_cast<std::size_t>(j)];
      if (i == j || a.empty() || b.empty()) continue;
      for (int axis = 0; axis < 3; ++axis) {
        if (a.hi[axis] != b.lo[axis] || !faces_meet(a, b, axis)) continue;
        const int side = before(axis, a.hi[axis]);
        const int front = side > 0 ? i : j, back = side > 0 ? j : i;
        if (side == 0) continue;
        after[static_cast<std::size_t>(front)].push_back(back);
        ++waiting[static_cast<std::size_t>(back)];
      }
    }
  std::priority_queue<int, std::vector<int>, std::greater<>> ready;
  for (int r = 0; r < n; ++r)
    if (!boxes[static_cast<std::size_t>(r)].empty() && waiting[static_cast<std::size_t>(r)] == 0) ready.push(r);
  std::vector<int> order;
  while (!ready.empty()) {
    const int r = ready.top();
    ready.pop();
    order.push_back(r);
    for (int next : after[static_cast<std::size_t>(r)])
      if (--waiting[static_cast<std::size_t>(next)] == 0) ready.push(next);
  }
  std::int64_t bricks = 0;
  for (const Box3& b : boxes) bricks += b.empty() ? 0 : 1;
  if (static_cast<std::int64_t>(order.size()) != bricks)
    throw std::invalid_argument("the ranks' boxes admit no visibility order (some bricks hide each other in a cycle)");
  for (int r = 0; r < n; ++r)
    if (boxes[static_cast<std::size_t>(r)].empty()) order.push_back(r);
  return order;
}

std::vector<int> BrickLayout::order(const Camera& camera, const VolumeFrame& frame) const {
  if (camera.perspective) {
    const Vec3d eye = frame.to_voxel(camera.position);
    return order_by([&](int a, std::int64_t plane) {
      const double p = static_cast<double>(plane);
      return eye[a] < p ? 1 : (eye[a] > p ? -1 : 0);
    });
  }
  const Vec3d d = frame.direction_to_voxel(camera.forward);
  return order_by([&](int a, std::int64_t) { return d[a] > 0 ? 1 : (d[a] < 0 ? -1 : 0); });
}

GhostExchange::GhostExchange(const BrickLayout& layout, int rank) : layout_(&layout), rank_(rank) {
  // What rank `to` lacks, piece by piece, and from whom: the same computation on both ends.
  const auto lacking = [&](int to, int from) {
    std::vector<Box3> pieces;
    const Box3 owner = layout.voxels(from);
    if (to == from || owner.empty()) return pieces;
    for (const Box3& part : box_minus(layout.stored(to), layout.given(to)))
      if (const Box3 piece = intersection(part, owner); !piece.empty()) pieces.push_back(piece);
    return pieces;
  };
  for (int peer = 0; peer < layout.size(); ++peer) {
    const std::vector<Box3> in = lacking(rank, peer), out = lacking(peer, rank);
    if (!in.empty()) receive_peers_.push_back(peer);
    for (const Box3& b : in) receives_.push_back({peer, b});
    if (!out.empty()) send_peers_.push_back(peer);
    for (const Box3& b : out) sends_.push_back({peer, b});
  }
  const auto bytes_for = [&](const std::vector<Piece>& pieces, int peer) {
    std::size_t n = 0;
    for (const Piece& p : pieces)
      if (p.peer == peer) n += static_cast<std::size_t>(box_voxels(p.box)) * voxel_bytes(layout.type());
    return n;
  };
  for (int peer : send_peers_) send_buffers_.emplace_back(bytes_for(sends_, peer));
  for (int peer : receive_peers_) receive_buffers_.emplace_back().reserve(bytes_for(receives_, peer));
}

void GhostExchange::fill(Communicator& comm, const void* mine, std::span<std::byte> into) {
  const BrickLayout& layout = *layout_;
  const std::size_t bytes = voxel_bytes(layout.type());
  const auto* src = static_cast<const std::byte*>(mine);
  const Box3 given = layout.given(rank_), stored = layout.stored(rank_);
  std::vector<Outgoing> outgoing;
  outgoing.reserve(send_peers_.size());
  for (std::size_t i = 0; i < send_peers_.size(); ++i) {
    std::size_t at = 0;
    for (const Piece& p : sends_) {
      if (p.peer != send_peers_[i]) continue;
      copy_box(src, given, send_buffers_[i].data() + at, p.box, p.box, bytes);
      at += static_cast<std::size_t>(box_voxels(p.box)) * bytes;
    }
    outgoing.push_back({send_peers_[i], send_buffers_[i]});
  }
  if (static_cast<std::int64_t>(into.size()) != box_voxels(stored) * static_cast<std::int64_t>(bytes))
    throw std::invalid_argument("the brick to fill has " + std::to_string(into.size()) + " bytes, not " +
                                std::to_string(box_voxels(stored) * static_cast<std::int64_t>(bytes)));
  comm.exchange(outgoing, receive_peers_, receive_buffers_, kGhostTag);
  copy_box(src, given, into.data(), stored, intersection(stored, given), bytes);
  for (std::size_t i = 0; i < receive_peers_.size(); ++i) {
    std::size_t at = 0;
    const Bytes& in = receive_buffers_[i];
    for (const Piece& p : receives_) {
      if (p.peer != receive_peers_[i]) continue;
      const std::size_t n = static_cast<std::size_t>(box_voxels(p.box)) * bytes;
      if (at + n > in.size())
        throw std::runtime_error("rank " + std::to_string(p.peer) + " sent " + std::to_string(in.size()) +
                                 " bytes of ghost voxels, fewer than planned");
      copy_box(in.data() + at, p.box, into.data(), stored, p.box, bytes);
      at += n;
    }
  }
}

}  // namespace sortlast
